#!/usr/bin/env bash
# Trains every experiment of the paper (VI-B-1 and VI-B-2: 17 experiments x 5 repeats x
# 350 PI^BB iterations), then exports the best policy of each to config/policies/ and draws
# the figures into out/figures/. Resumable: run it again after an interruption and it
# continues where it stopped (finished runs are not redone).
#
#   launch_scripts/train_paper_experiments.sh [extra cpg-rbf train arguments, e.g. --iterations 100]
#
# Order: MORF first (its converged semi-indirect policy is MORF-D's prior knowledge), then
# MORF-D, the prior-knowledge run, Laikago and Alpha.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

cargo build --release --bin cpg-rbf
cpg=target/release/cpg-rbf
exp=config/experiments

for robot in morf morf_d laikago alpha; do
    for variant in indirect semi_indirect direct cpg_only; do
        "$cpg" train "$exp/${robot}_${variant}.yaml" --plain "$@"
    done
    if [[ $robot == morf ]]; then
        "$cpg" export-policies --experiment morf_semi_indirect
    fi
    if [[ $robot == morf_d ]]; then
        "$cpg" train "$exp/morf_d_semi_indirect_prior.yaml" --plain "$@"
    fi
done
"$cpg" export-policies
"$cpg" figures
