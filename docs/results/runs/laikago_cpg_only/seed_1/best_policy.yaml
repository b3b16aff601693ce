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
    - -0.8390093603482074
    - -0.147925837252174
    thigh:
    - 1.7825946880041998
    - 0.33896544331237627
    calf:
    - 1.3388007625633034
    - -0.2392285466164337
provenance:
  seed: 1
  iteration: 302
  return: 2.493158129801005
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
