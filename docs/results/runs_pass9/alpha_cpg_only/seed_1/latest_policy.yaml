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
    - 2.7430383434828123
    - -0.07564878279664523
    CF:
    - 0.6464922326737474
    - -0.1552766271739313
    FT:
    - 0.3518431543313686
    - 0.7246521818907655
provenance:
  seed: 1
  iteration: 350
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
