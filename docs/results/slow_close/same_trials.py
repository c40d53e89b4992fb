"""Whether two runs of the same draws are the same trials: per seed in both directories, the
success, pose error, final goal distance and execution time of each, and whether the true
object paths are identical. Usage:

    python docs/results/slow_close/same_trials.py DIR_A DIR_B
"""
import json,glob,sys
def load(d):
    r={}
    for f in glob.glob(d+'/trials/*.json'):
        j=json.load(open(f)); r[j['seed']]=j
    return r
a=load(sys.argv[1]); b=load(sys.argv[2])
for s in sorted(set(a)&set(b)):
    x,y=a[s],b[s]
    print(s, [(k,x[k],y[k]) for k in ('success','avg_pose_error_mm','final_goal_distance_mm','execution_time_s')], x['series']['true_xy']==y['series']['true_xy'])
