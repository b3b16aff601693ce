version: 1
robot: laikago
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
    hip:
    - -0.6632537268711372
    - -0.2121056966334819
    thigh:
    - 1.4558124492422593
    - 0.18173811884031724
    calf:
    - 1.0731118229602923
    - -0.09367507090424741
provenance:
  seed: 4
  iteration: 250
  return: 2.2256057399373512
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
