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
    - 1.785730413284775
    - -0.633092746501823
    thigh:
    - -2.5763680528761963
    - 0.043857568598471244
    calf:
    - 1.3025387175101077
    - -0.9871008807959989
provenance:
  seed: 2
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
