"""Two arms of a generalization run side by side, draw by draw (success, estimate lost, final goal
distance, the load stops), then each arm's successes and lost estimates by shape. Usage:

    python docs/results/slow_close/by_draw.py OFF_DIR ON_DIR
"""
import sys

from drake_hand.experiments.paired import load_trials

a, b = (load_trials(d, "proximity") for d in sys.argv[1:3])
for s in sorted(a):
    x,y=a[s],b[s]
    print(f"{s:6d} {x['task']['shape']:8s} off {int(x['success'])} lost {int(x['estimate_lost'])} goal {x['final_goal_distance_mm']:6.1f} | on {int(y['success'])} lost {int(y['estimate_lost'])} goal {y['final_goal_distance_mm']:6.1f} stops {y['close_load_stops']}")
for nm,d in (('off',a),('on',b)):
    for sh in ('cylinder','box'):
        v=[t for t in d.values() if t['task']['shape']==sh]
        print(nm, sh, sum(t['success'] for t in v), '/', len(v), 'lost', sum(bool(t['estimate_lost']) for t in v))
