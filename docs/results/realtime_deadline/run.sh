#!/bin/bash
# The interleaved real-time runs of plan.md: bash docs/results/realtime_deadline/run.sh idle|loaded
# from the repository root (writes out/realtime_deadline/COND_N_ARM.json, ARM in off on on off;
# "loaded" runs one pure-Python busy loop beside them).
set -u
cond=$1
out=out/realtime_deadline
mkdir -p "$out"
hog=""
if [ "$cond" = loaded ]; then python3.12 -c "while True: pass" & hog=$!; fi
n=0
for arm in off on on off; do
  n=$((n+1))
  /usr/bin/time -f "sum %e s" python3.12 -c "sum(range(10**8))" 2>> "$out/${cond}_speed.txt"
  if [ $arm = off ]; then sc="--scenario docs/results/realtime_deadline/no_deadline.yaml"; else sc=""; fi
  .venv/bin/drake-hand trial --realtime $sc --json "$out/${cond}_${n}_${arm}.json" > "$out/${cond}_${n}_${arm}.log" 2>&1
done
[ -n "$hog" ] && kill $hog
