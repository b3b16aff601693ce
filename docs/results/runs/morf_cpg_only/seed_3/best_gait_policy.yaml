version: 1
robot: morf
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
    - 2.525976513741703
    - -0.08624460785587873
    CF:
    - 0.6962093419657016
    - -0.027367404833199376
    FT:
    - 1.1085159408026597
    - 0.3969893715420953
provenance:
  seed: 3
  iteration: 110
  return: 0.6085274161274281
  experiment: morf_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
