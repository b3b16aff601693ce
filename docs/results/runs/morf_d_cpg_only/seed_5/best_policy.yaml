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
    - 3.278468454957474
    - -0.25090875485303477
    CF:
    - 0.583286265708882
    - -0.012972818621688122
    FT:
    - 1.0897074840271206
    - 0.651596581120421
provenance:
  seed: 5
  iteration: 125
  return: -4.074746277349943
  experiment: morf_d_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
