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
    - -1.2113726831800231
    - -0.05231079136671164
    thigh:
    - 1.5269504038828208
    - 0.44103986894507097
    calf:
    - 1.2622347258630404
    - -0.34689787344969397
provenance:
  seed: 5
  iteration: 110
  return: 1.6208523400644894
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
