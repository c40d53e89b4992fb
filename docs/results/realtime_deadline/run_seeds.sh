#!/bin/bash
# Seeds 0-4, the deadline off then on for each (plan.md, "More seeds"): from the repository root,
# bash docs/results/realtime_deadline/run_seeds.sh (writes out/realtime_deadline/seed_S_ARM.json).
set -u
out=out/realtime_deadline
mkdir -p "$out"
for seed in 0 1 2 3 4; do
  for arm in off on; do
    /usr/bin/time -f "sum %e s" python3.12 -c "sum(range(10**8))" 2>> "$out/seeds_speed.txt"
    if [ $arm = off ]; then sc="--scenario docs/results/realtime_deadline/no_deadline.yaml"; else sc=""; fi
    .venv/bin/drake-hand trial --realtime --seed $seed $sc --json "$out/seed_${seed}_${arm}.json" > "$out/seed_${seed}_${arm}.log" 2>&1
  done
done
