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
    - 2.7618625998614172
    - 0.001711726761888542
    CF:
    - 0.4450061414232379
    - -0.058211517344132206
    FT:
    - 0.6219679887712103
    - 0.3031399616681125
provenance:
  seed: 5
  iteration: 265
  return: -0.2932358253357656
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
