#!/bin/bash
cd "$(dirname "$0")/../../.."
# Each arm's fields are explicit: since session 28 the defaults are a 4 N stop at 0.1 rad/s.
S=10183,10184,10186,10188,10198,10200,10201,10204,10206,10207,10212,10218,10227,10231,10238,10243,10251,10252,10258,10261,10266,10276,10278
.venv/bin/drake-hand generalize --seeds $S --workers 2 --no-replays --out out/close_contact/gen_eval_off --scenario-text "{controller: {close_contact_tension: 0.0, close_rate: 0.25}}" >> out/close_contact/gen_eval_off.log 2>&1
.venv/bin/drake-hand generalize --seeds $S --workers 2 --no-replays --out out/close_contact/gen_eval_on \
  --scenario-text "{controller: {close_contact_tension: 10.0, close_rate: 0.25}}" >> out/close_contact/gen_eval_on.log 2>&1
