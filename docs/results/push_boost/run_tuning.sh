#!/bin/bash
# Tuning seeds only: push boost (2x, released within 2 mm of the goal) on the generalization
# tuning seeds 0-29 (the nine boxes already in gen_box_boost2_band are resumed) and on the
# default scenario's tuning seeds 0-19 in both worlds; one default-arm trial (seed 0) checks
# that the on-record baselines reproduce on this VM.
cd /work/main
T="{servo: {current_boost_max: 2.0}, controller: {push_boost: 2.0, push_boost_release: 0.002}}"
.venv/bin/drake-hand generalize --seeds 0:30 --workers 2 --no-replays --out /work/s25/gen_box_boost2_band \
  --scenario-text "$T" >> /work/s25/gen_full.log 2>&1
.venv/bin/drake-hand experiment --scenario diagrams/default.yaml --sensing proximity --seeds 0:20 --workers 2 \
  --no-replays --out /work/s25/nom_boost --scenario-text "$T" >> /work/s25/nom_boost.log 2>&1
.venv/bin/drake-hand experiment --scenario diagrams/realistic.yaml --sensing proximity --seeds 0:20 --workers 2 \
  --no-replays --out /work/s25/real_boost --scenario-text "$T" >> /work/s25/real_boost.log 2>&1
.venv/bin/drake-hand experiment --scenario diagrams/default.yaml --sensing proximity --seeds 0:1 \
  --no-replays --out /work/s25/nom_base_check >> /work/s25/nom_base_check.log 2>&1
