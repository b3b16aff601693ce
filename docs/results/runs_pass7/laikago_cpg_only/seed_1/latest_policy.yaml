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
    - -0.00268475233250431
    - -0.23607476854425466
    thigh:
    - -0.042824487121324556
    - -0.33780309806147263
    calf:
    - 1.1048062049053884
    - -0.7636369319475234
provenance:
  seed: 1
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
