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
    - 0.6253035397946661
    - -0.19126585781487546
    thigh:
    - -0.281559041647486
    - -0.3503846020488514
    calf:
    - 1.1310659941362329
    - -0.8139929431675447
provenance:
  seed: 2
  iteration: 30
  return: -5.509671407819065
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
