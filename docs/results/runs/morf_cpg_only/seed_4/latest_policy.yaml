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
    - 2.9906500194055874
    - -0.03992027035082262
    CF:
    - 1.4701684578445582
    - -0.17265577702210114
    FT:
    - -0.7860419722260784
    - 0.28493744872678145
provenance:
  seed: 4
  iteration: 350
  experiment: morf_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
