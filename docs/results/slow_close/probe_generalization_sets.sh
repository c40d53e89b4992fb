#!/bin/bash
# Which of the README's six generalization evaluation sets' draws (10000-10179) the new close
# changes: the approach-and-close probe in both arms (it chooses nothing, it lists the draws
# whose close winds a finger); run_generalization_sets.sh then reruns those in closed loop.
cd "$(dirname "$0")/../../.."
OUT=${OUT:-out/slow_close}
source docs/results/slow_close/arms.sh
probe_arms 10000:10180 gen_sets_probe
