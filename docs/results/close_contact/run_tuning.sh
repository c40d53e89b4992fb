#!/bin/bash
cd "$(dirname "$0")/../../.."
# Each arm's fields are explicit: since session 28 the defaults are a 4 N stop at 0.1 rad/s.
S=3,16,26,28,29,33,34,38,39,41,52,54,56,63,64,71,78,80,85,89,92,95,96
.venv/bin/drake-hand generalize --seeds $S --workers 2 --no-replays --out out/close_contact/gen_tune_off --scenario-text "{controller: {close_contact_tension: 0.0, close_rate: 0.25}}" >> out/close_contact/gen_tune_off.log 2>&1
.venv/bin/drake-hand generalize --seeds $S --workers 2 --no-replays --out out/close_contact/gen_tune_on \
  --scenario-text "{controller: {close_contact_tension: 10.0, close_rate: 0.25}}" >> out/close_contact/gen_tune_on.log 2>&1
