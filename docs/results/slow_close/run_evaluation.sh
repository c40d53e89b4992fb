#!/bin/bash
# Evaluation (fresh draws 10280-10379): the probe in both arms lists the draws the slower close
# changes; both arms then run the full trial on those draws.
cd "$(dirname "$0")/../../.."
OUT=${OUT:-out/slow_close}
P=docs/results/close_contact/close_probe.py
ON="{controller.close_contact_tension: 4.0, controller.close_rate: 0.1}"
.venv/bin/python $P 10280:10380 $OUT/eval_probe_off.json > $OUT/eval_probe_off.log 2>&1 &
.venv/bin/python $P 10280:10380 $OUT/eval_probe_on.json "$ON" > $OUT/eval_probe_on.log 2>&1
wait
.venv/bin/python docs/results/slow_close/probe_diff.py $OUT/eval_probe_off.json \
  $OUT/eval_probe_on.json > $OUT/eval_probe_diff.txt
S=$(tail -2 $OUT/eval_probe_diff.txt | head -1 | sed 's/.*differ: //')
for A in off on; do
  X=$([ $A = on ] && echo '{controller: {close_contact_tension: 4.0, close_rate: 0.1}}' || echo '{}')
  .venv/bin/drake-hand generalize --seeds $S --workers 2 --no-replays --out $OUT/gen_eval_$A \
    --scenario-text "$X" >> $OUT/gen_eval_$A.log 2>&1
done
