version: 1
robot: morf_d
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
    - 4.123013765233554
    - -0.4598863620779121
    CF:
    - 0.4725447651982853
    - -0.04624352137043271
    FT:
    - 1.4393272172060831
    - 0.6378311190045318
provenance:
  seed: 2
  iteration: 151
  return: -4.132271019340512
  experiment: morf_d_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
