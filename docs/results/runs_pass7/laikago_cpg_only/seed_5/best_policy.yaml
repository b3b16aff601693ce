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
    - -0.6789206858242878
    - -0.15403107974458713
    thigh:
    - 1.9648822204183087
    - 0.21685021384598752
    calf:
    - 0.804343768466075
    - -0.21261591425904536
provenance:
  seed: 5
  iteration: 219
  return: 2.4220015132418684
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
