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
    - -0.489559044001905
    - -0.2672632424541944
    thigh:
    - 1.9828922358341456
    - -0.36569753988762194
    calf:
    - 1.909600427535991
    - -0.8957765924744803
provenance:
  seed: 3
  iteration: 344
  return: -0.1453196056768952
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
