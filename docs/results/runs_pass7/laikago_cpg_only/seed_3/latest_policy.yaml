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
    - -1.5618768667941478
    - -0.11706869552897489
    thigh:
    - 4.239451627986977
    - 0.6414333493297648
    calf:
    - 1.8505941668575776
    - -0.7606024602681227
provenance:
  seed: 3
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
