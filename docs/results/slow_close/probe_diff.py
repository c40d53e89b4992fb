"""Which draws the slower close changes: two close_probe.py outputs (the same draws, each arm),
compared command by command. Prints the draws whose motor commands differ at any sample, with
each arm's time of the first MPPI decision and the true object's displacement then, and checks
that the rest are the same trial (identical commands and object poses). Usage:

    python docs/results/slow_close/probe_diff.py OFF.json ON.json
"""
import json
import sys

import numpy as np

off, on = (json.load(open(p)) for p in sys.argv[1:3])
assert [d["seed"] for d in off] == [d["seed"] for d in on], "the two probes ran other draws"
differ, same = [], []
for a, b in zip(off, on):
    ca = np.array([r["cmd"] for r in a["rows"]])
    cb = np.array([r["cmd"] for r in b["rows"]])
    n = min(len(ca), len(cb))
    if len(ca) != len(cb) or not np.array_equal(ca[:n], cb[:n]):
        differ.append(a["seed"])
        mv = lambda d: np.round((np.array(d["rows"][-1]["truth"][:2])  # noqa: E731
                                 - d["rows"][0]["truth"][:2]) * 1e3, 1).tolist()
        print(f'{a["seed"]:6d} {a["task"]["shape"]:8s} stops {b["close_load_stops"]}  '
              f'moved off {mv(a)} on {mv(b)} mm')
    else:
        ta = np.array([r["truth"] for r in a["rows"]])
        tb = np.array([r["truth"] for r in b["rows"]])
        assert np.array_equal(ta, tb), f'seed {a["seed"]}: same commands, other object path'
        same.append(a["seed"])
print(f"{len(differ)} of {len(off)} differ: {','.join(map(str, differ))}")
print(f"{len(same)} identical (commands and object path)")
