# The two arms' fields, explicit (the scenario defaults are the second since session 28):
# for close_probe.py (its "section.field" form) and for --scenario-text.
P=docs/results/close_contact/close_probe.py
OFF_P="{controller.close_contact_tension: 0.0, controller.close_rate: 0.25}"
ON_P="{controller.close_contact_tension: 4.0, controller.close_rate: 0.1}"
OFF="{controller: {close_contact_tension: 0.0, close_rate: 0.25}}"
ON="{controller: {close_contact_tension: 4.0, close_rate: 0.1}}"

# The README's six generalization evaluation sets (10000-10179), folders under docs/results/.
GEN_SETS="step_success/generalization realistic_replication/generalization_second_set
  generalization_third_set/third_set generalization_fourth_set/fourth_set
  servo_current/eval_gen_base push_boost/evaluation/eval_gen_base"

# arm_fields on|off: that arm's --scenario-text.
arm_fields() { [ "$1" = on ] && echo "$ON" || echo "$OFF"; }

# probe_arms SEEDS NAME: the approach-and-close probe in both arms at once (GEN=0 BASE=...
# before the call pass through), writing $OUT/NAME_{off,on}.{json,log}; then probe_diff.py's
# list of the draws that differ, $OUT/NAME_diff.txt.
probe_arms() {
  .venv/bin/python $P "$1" $OUT/$2_off.json "$OFF_P" > $OUT/$2_off.log 2>&1 &
  .venv/bin/python $P "$1" $OUT/$2_on.json "$ON_P" > $OUT/$2_on.log 2>&1
  wait
  .venv/bin/python docs/results/slow_close/probe_diff.py $OUT/$2_off.json $OUT/$2_on.json \
    > $OUT/$2_diff.txt
}

# differing_draws NAME: the comma-separated draws that $OUT/NAME_diff.txt lists as differing.
differing_draws() { tail -2 $OUT/$1_diff.txt | head -1 | sed 's/.*differ: //'; }
