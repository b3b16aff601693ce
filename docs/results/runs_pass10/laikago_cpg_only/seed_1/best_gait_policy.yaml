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
    - -0.7165263680366853
    - -0.24249363926215792
    thigh:
    - 3.662198376758193
    - 0.6879240840647964
    calf:
    - 1.7772080648434552
    - -0.6898555925916546
provenance:
  seed: 1
  iteration: 310
  return: 2.211609457263965
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
