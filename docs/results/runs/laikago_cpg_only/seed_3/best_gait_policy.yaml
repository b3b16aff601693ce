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
    - -0.7416897641625108
    - -0.34797402157285234
    thigh:
    - 3.2691769383565585
    - 0.44481954239590815
    calf:
    - 1.4405369985348675
    - -0.45412848361347813
provenance:
  seed: 3
  iteration: 275
  return: 2.2587617664357063
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
