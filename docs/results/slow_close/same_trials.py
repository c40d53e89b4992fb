"""Whether two runs of the same draws are the same trials: per seed in both directories, the
success, pose error, final goal distance and execution time of each, and whether the true
object paths are identical. Usage:

    python docs/results/slow_close/same_trials.py DIR_A DIR_B
"""
import sys

from drake_hand.experiments.paired import load_trials

a, b = (load_trials(d, "proximity") for d in sys.argv[1:3])
for s in sorted(set(a)&set(b)):
    x,y=a[s],b[s]
    print(s, [(k,x[k],y[k]) for k in ('success','avg_pose_error_mm','final_goal_distance_mm','execution_time_s')], x['series']['true_xy']==y['series']['true_xy'])
