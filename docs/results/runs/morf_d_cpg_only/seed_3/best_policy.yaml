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
    - 2.7108460272656045
    - -0.01727286475083133
    CF:
    - 0.7871722410897086
    - -0.3714628246088782
    FT:
    - 0.04767828652493078
    - 0.6147679103966617
provenance:
  seed: 3
  iteration: 105
  return: -3.2073489999415044
  experiment: morf_d_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
