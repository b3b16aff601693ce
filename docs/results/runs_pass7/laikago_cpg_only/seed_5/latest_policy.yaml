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
    - -0.5719580492762834
    - -0.23682141544839896
    thigh:
    - 2.0246548612248523
    - 0.19434642229579813
    calf:
    - 0.7891363891654444
    - -0.20100907316075312
provenance:
  seed: 5
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
