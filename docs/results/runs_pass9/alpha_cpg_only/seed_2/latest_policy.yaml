version: 1
robot: alpha
controller: cpg_only
encoding: indirect
network:
  alpha: 1.01
  phi_rad: 0.031415926535897934
  rate_hz: 60.0
  rbf_kernels: 20
  rbf_variance: 0.04
  output:
    map: tanh
    max_excursion_rad: 1.0
weights:
  all:
    TC:
    - 2.334967747122065
    - -0.08254344949542658
    CF:
    - 0.5600141690033466
    - 0.03464321756568728
    FT:
    - -0.12467374979888443
    - 0.07560587603187076
provenance:
  seed: 2
  iteration: 350
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
