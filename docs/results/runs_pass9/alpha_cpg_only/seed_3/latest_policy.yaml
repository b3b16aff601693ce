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
    - 2.414854271447784
    - 0.004646890041286083
    CF:
    - 0.8583393938861502
    - -0.13291584790447353
    FT:
    - -0.09689591438272746
    - 0.24574664488283451
provenance:
  seed: 3
  iteration: 350
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
