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
    - -1.0294758031369269
    - -0.22327751841127752
    thigh:
    - 3.63835506011605
    - 0.5395056648644894
    calf:
    - 0.7284682688837374
    - -0.6900174523759267
provenance:
  seed: 4
  iteration: 347
  return: 2.0879335911155357
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
