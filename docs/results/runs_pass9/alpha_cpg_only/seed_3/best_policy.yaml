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
    - 2.75021463367027
    - 0.03281576503543986
    CF:
    - 0.7216297424590287
    - -0.11858240685821461
    FT:
    - -0.2798639896554879
    - 0.23077374968660042
provenance:
  seed: 3
  iteration: 255
  return: 0.8446693756035787
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
