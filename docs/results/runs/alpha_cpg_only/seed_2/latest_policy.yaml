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
    - 2.411097213456106
    - -0.09082404567751427
    CF:
    - 0.591344080441105
    - -0.004046049397250694
    FT:
    - -0.24209821228521755
    - 0.07343133767575755
provenance:
  seed: 2
  iteration: 350
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
