version: 1
robot: morf_d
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
    - 4.059735419967866
    - -0.2466615331473528
    CF:
    - 0.17794692401701795
    - 0.007969013820243762
    FT:
    - 1.6475858365113107
    - 0.5441088244413029
provenance:
  seed: 2
  iteration: 350
  experiment: morf_d_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
