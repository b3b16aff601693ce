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
    - 2.972185728312291
    - 0.009012451681092451
    CF:
    - 0.6563756734145779
    - -0.1002417551496732
    FT:
    - -0.2116973371321067
    - 0.46067714723431125
provenance:
  seed: 1
  iteration: 171
  return: -0.037694621235380366
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
