#!/bin/bash
# Evaluation (fresh draws 10280-10379): the probe in both arms lists the draws the slower close
# changes; both arms then run the full trial on those draws. Each arm's fields are explicit.
cd "$(dirname "$0")/../../.."
OUT=${OUT:-out/slow_close}
source docs/results/slow_close/arms.sh
probe_arms 10280:10380 eval_probe
S=$(differing_draws eval_probe)
.venv/bin/drake-hand generalize --seeds $S --workers 2 --no-replays --out $OUT/gen_eval_on \
  --scenario-text "$ON" >> $OUT/gen_eval_on.log 2>&1
.venv/bin/drake-hand generalize --seeds $S --workers 2 --no-replays --out $OUT/gen_eval_off \
  --scenario-text "$OFF" >> $OUT/gen_eval_off.log 2>&1
