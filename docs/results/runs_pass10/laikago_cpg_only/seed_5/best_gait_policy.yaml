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
    - -0.5745562673912868
    - -0.5476949839645685
    thigh:
    - 1.4281696368275472
    - -0.04416501261326927
    calf:
    - 1.1679643603680425
    - -1.2363340967023049
provenance:
  seed: 5
  iteration: 225
  return: -0.6053483398541698
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
