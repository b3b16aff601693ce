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
    - -0.7508821087197447
    - -0.7329170193831951
    thigh:
    - 1.8239824688119197
    - -0.157169098657108
    calf:
    - 1.0818604140531065
    - -1.039190789512014
provenance:
  seed: 3
  iteration: 70
  return: -0.726909093046401
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
