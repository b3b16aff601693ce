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
    - 2.485306443229577
    - 0.004034386339516721
    CF:
    - 0.5227818467426074
    - 0.00028558172894251055
    FT:
    - 0.5320428852310518
    - 0.5128233291010597
provenance:
  seed: 3
  iteration: 173
  return: 0.6598544945842659
  experiment: morf_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
