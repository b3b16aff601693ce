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
    - 2.743476416814754
    - 0.09816711432287158
    CF:
    - 0.9706956012074722
    - -0.09146082295919938
    FT:
    - 1.0775278293870976
    - 0.6112864376169136
provenance:
  seed: 5
  iteration: 350
  experiment: morf_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
