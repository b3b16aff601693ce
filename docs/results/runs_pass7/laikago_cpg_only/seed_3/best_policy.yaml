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
    - -1.7164197160730812
    - -0.10300328114251883
    thigh:
    - 4.305960264714615
    - 0.6457437648419856
    calf:
    - 1.8275002765485826
    - -0.7767134215212347
provenance:
  seed: 3
  iteration: 306
  return: 2.4014442772663833
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
