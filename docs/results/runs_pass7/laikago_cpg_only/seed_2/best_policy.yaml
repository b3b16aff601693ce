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
    - 1.8265696876138235
    - -0.5846336787129971
    thigh:
    - -2.373299660756314
    - 0.04025957861892428
    calf:
    - 1.3733054833115705
    - -0.9514289936763832
provenance:
  seed: 2
  iteration: 346
  return: 0.37760677317373614
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
