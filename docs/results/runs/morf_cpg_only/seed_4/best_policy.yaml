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
    - 2.680454411553429
    - -0.01287037719856609
    CF:
    - 0.8205794569843325
    - -0.08376224623634335
    FT:
    - -1.4668280523584194
    - 0.4137215862476016
provenance:
  seed: 4
  iteration: 209
  return: 0.676865598027571
  experiment: morf_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
