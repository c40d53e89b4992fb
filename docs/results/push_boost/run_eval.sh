#!/bin/bash
# Evaluation (docs/results/push_boost/plan.md): fresh generalization seeds 10150-10179, the
# default and the push boost, the same commit, this session.
cd /work/main
T="{servo: {current_boost_max: 2.0}, controller: {push_boost: 2.0, push_boost_release: 0.002}}"
.venv/bin/drake-hand generalize --seeds 10150:10180 --workers 2 --no-replays --out /work/s25/eval_gen_base \
  >> /work/s25/eval_gen_base.log 2>&1
.venv/bin/drake-hand generalize --seeds 10150:10180 --workers 2 --no-replays --out /work/s25/eval_gen_boost \
  --scenario-text "$T" >> /work/s25/eval_gen_boost.log 2>&1
