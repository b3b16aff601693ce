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
    - -0.7072058451390516
    - -0.26304900802853165
    thigh:
    - 1.3686308542299948
    - 0.3255521615726056
    calf:
    - 1.323332857289344
    - -0.22616673551864686
provenance:
  seed: 4
  iteration: 340
  return: 1.731496763210199
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
