name: morf_indirect
description: "VI-B-1: MORF, CPG-RBF network, indirect encoding, from a random start"
robot: morf
controller: cpg_rbf
encoding: indirect
iterations: 350
repeats: 5
seed: 1
initial_policy: random
