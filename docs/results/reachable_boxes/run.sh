#!/bin/bash
# The runs of plan.md, from the repository root with the project's venv: the nine tuning boxes
# redrawn at 35-45 mm, with the filter (proximity) and with the ground truth (fiducial).
set -e
OUT=${1:-out/reachable_boxes}
R=docs/results/reachable_boxes/small_boxes.yaml
.venv/bin/drake-hand generalize --ranges $R --seeds 0:30 --trials 30 --shapes box --workers 2 \
    --no-replays --out $OUT/tuning_boxes
.venv/bin/drake-hand generalize --ranges $R --seeds 0:30 --trials 30 --shapes box --workers 2 \
    --sensing fiducial --no-replays --out $OUT/tuning_boxes_fiducial
