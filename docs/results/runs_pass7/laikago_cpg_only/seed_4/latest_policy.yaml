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
    - -1.0448234039480553
    - -0.2552294360222681
    thigh:
    - 3.7711589995894843
    - 0.5197692399357975
    calf:
    - 0.6869912860848943
    - -0.7484848468843985
provenance:
  seed: 4
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
