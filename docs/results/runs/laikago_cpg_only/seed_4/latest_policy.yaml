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
    - -0.7001837292282634
    - -0.21995752081086095
    thigh:
    - 1.3834647395869863
    - 0.29748565570316227
    calf:
    - 1.2712114896584108
    - -0.3079816473654747
provenance:
  seed: 4
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
