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
    - 2.588596177318636
    - -0.05838582055602268
    CF:
    - 0.8552286624105511
    - -0.13732457044428628
    FT:
    - -0.4945933576864115
    - 0.20837109587191072
provenance:
  seed: 2
  iteration: 303
  return: -0.09664045292362303
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
