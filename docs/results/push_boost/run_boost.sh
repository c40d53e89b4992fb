#!/bin/bash
# Tuning seeds only: the nine boxes of generalization tuning seeds 0-29 with the push-force boost.
cd /work/main
arm() {  # name boost seeds...
  local name=$1 boost=$2; shift 2
  for s in "$@"; do
    .venv/bin/drake-hand generalize --seeds $s:$((s+1)) --no-replays --out /work/s25/$name \
      --scenario-text "{servo: {current_boost_max: $boost}, controller: {push_boost: $boost}}" \
      >> /work/s25/$name.log 2>&1
  done
}
arm gen_box_boost2 2.0 7 17 21 28 26 &
arm gen_box_boost2 2.0 11 29 23 18 &
wait
