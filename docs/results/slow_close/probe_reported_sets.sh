#!/bin/bash
# Which of the README's reported evaluation trials the new close changes: the probe in both
# arms on the default scenario's evaluation seeds 10000-10149 in each world (approach and
# close only; it chooses nothing, it lists the trials whose close winds a finger).
cd "$(dirname "$0")/../../.."
OUT=${OUT:-out/slow_close}
source docs/results/slow_close/arms.sh
for B in default realistic; do
  GEN=0 BASE=diagrams/$B.yaml probe_arms 10000:10150 ${B}_eval_probe
done
