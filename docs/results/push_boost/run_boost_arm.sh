#!/bin/bash
# Tuning seeds only: the nine boxes of generalization tuning seeds 0-29, push boost 2x released
# within 2 mm of the goal instead of 10 mm. Run twice with the same scenario text, under two
# builds of the controller (plan.md): `run_boost_arm.sh gen_box_boost2_r2` (arm B) and, with the
# anti-windup band scaled by the current factor, `run_boost_arm.sh gen_box_boost2_band` (arm C).
name=$1
cd /work/main
arm() {  # name text seeds...
  local name=$1 text=$2; shift 2
  for s in "$@"; do
    .venv/bin/drake-hand generalize --seeds $s:$((s+1)) --no-replays --out /work/s25/$name \
      --scenario-text "$text" >> /work/s25/$name.log 2>&1
  done
}
T="{servo: {current_boost_max: 2.0}, controller: {push_boost: 2.0, push_boost_release: 0.002}}"
arm "$name" "$T" 7 17 21 28 26 &
arm "$name" "$T" 11 29 23 18 &
wait
