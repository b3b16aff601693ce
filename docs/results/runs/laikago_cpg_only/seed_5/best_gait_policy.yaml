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
    - -0.9506528868950096
    - -0.2740098149325372
    thigh:
    - 1.5324670729920493
    - 0.37178980303464776
    calf:
    - 1.3071839399855676
    - -0.2876150741590405
provenance:
  seed: 5
  iteration: 235
  return: 1.9620776147892023
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
