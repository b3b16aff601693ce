version: 1
robot: morf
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
    TC:
    - 2.576248949334266
    - 0.012061168239694949
    CF:
    - 0.7085565930188854
    - -0.005430281589187857
    FT:
    - 0.6636874488829748
    - 0.45725659837281474
provenance:
  seed: 2
  iteration: 70
  return: 0.6588180914773685
  experiment: morf_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
