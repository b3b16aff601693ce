version: 1
robot: alpha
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
    - 2.6838182252607816
    - -0.1009668826106538
    CF:
    - 0.8893788618969385
    - -0.10622683594025804
    FT:
    - 0.015523751500888312
    - 0.4576362920192617
provenance:
  seed: 1
  iteration: 350
  return: -0.6155737523505336
  experiment: alpha_cpg_only
  note: best real-gait policy of 2 repeats (iteration 350; real gait on 100 % of 4 fresh episodes and 24 of 24 under physics variations, mean velocity 0.082 m/s); cpg-rbf export-policies
