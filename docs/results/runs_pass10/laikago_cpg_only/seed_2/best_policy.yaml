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
    - 1.6690214739876832
    - -0.7340991795947991
    thigh:
    - -3.3776408928097923
    - -0.01179963626526408
    calf:
    - 1.213806575110572
    - -0.7543769695348528
provenance:
  seed: 2
  iteration: 319
  return: 0.7174452226148194
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
