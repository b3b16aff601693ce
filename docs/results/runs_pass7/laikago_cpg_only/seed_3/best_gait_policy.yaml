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
    - -1.5118355549299525
    - -0.14836420944481662
    thigh:
    - 4.40275232660534
    - 0.7245707802502566
    calf:
    - 1.9399603074793228
    - -0.8770832115539337
provenance:
  seed: 3
  iteration: 320
  return: 1.8066786956597785
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
