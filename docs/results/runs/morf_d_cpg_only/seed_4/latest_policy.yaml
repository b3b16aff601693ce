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
    - 4.352384463988009
    - -0.4406076564693893
    CF:
    - 0.9151947299902417
    - -0.018890858570685357
    FT:
    - 0.4529469230944564
    - 0.6590338862369031
provenance:
  seed: 4
  iteration: 350
  experiment: morf_d_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
