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
    - 1.5766847649642866
    - -0.7423223555200934
    thigh:
    - -3.089822578809543
    - 0.02599370465814906
    calf:
    - 1.2590078624842098
    - -0.8692986091720879
provenance:
  seed: 2
  iteration: 290
  return: 0.5922092799901849
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
