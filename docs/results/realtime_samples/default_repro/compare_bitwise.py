"""Per seed: success, pose error, final goal distance, execution time of two trial directories
(A, B), side by side to the sixth decimal.

    python docs/results/realtime_samples/default_repro/compare_bitwise.py A B
"""
import json,glob,sys
def load(d):
    return {json.load(open(f))['seed']: json.load(open(f)) for f in glob.glob(d+'/trials/proximity_*.json')}
a=load(sys.argv[1]); b=load(sys.argv[2])
for s in sorted(b):
    ta,tb=a[s],b[s]
    print(s, ta['success'], tb['success'], f"{ta['avg_pose_error_mm']:.6f} {tb['avg_pose_error_mm']:.6f}", f"{ta['final_goal_distance_mm']:.6f} {tb['final_goal_distance_mm']:.6f}", ta['execution_time_s'], tb['execution_time_s'])
