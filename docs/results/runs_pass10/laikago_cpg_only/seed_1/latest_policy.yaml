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
    - -1.0545214585685612
    - -0.38357027265269145
    thigh:
    - 3.2238950331615577
    - 0.6875893064484941
    calf:
    - 1.878206602763704
    - -0.6368380257620614
provenance:
  seed: 1
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
