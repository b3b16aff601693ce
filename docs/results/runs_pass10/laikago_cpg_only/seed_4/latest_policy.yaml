version: 1
robot: laikago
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
    hip:
    - 0.16452232924402968
    - -0.1795589330936891
    thigh:
    - 0.013591215822654233
    - -0.3086798247702534
    calf:
    - 1.186250712692084
    - -0.8121108725907163
provenance:
  seed: 4
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
