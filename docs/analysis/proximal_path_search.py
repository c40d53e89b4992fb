"""Can the proximal joints alone carry the paper's cylinder across the hand? (docs/hand_design.md)

Planar kinematics only (numpy, no Drake): a left finger with its base at (-B, 0), links L0, L1 and
the distal joint to pad-centre distance Lt, straight along +y at zero, flexing clockwise. The
distal joints are held at fixed curls (c1, c2) and only j0 moves; the object (radius 40 mm, pad
radius 30 mm) follows the straight path from x = -45 to +45 mm at y = 45 and 40 mm (pressed
toward the palm). For every path point the pad's first contact while flexing from 0 is found,
links must clear the object by 3 mm, and the "push quality" is the x component of the contact
normal (pad -> object): 1 is a head-on push, 0 a pad pressing toward the palm. The hand is
symmetric, so the right finger's path is the mirror image and has the same worst case.

Run: python docs/analysis/proximal_path_search.py
"""

import itertools

import numpy as np

REACH = 0.04 + 0.03  # object radius + pad radius, m
J0 = np.deg2rad(np.linspace(0, 90, 451))
XS = np.linspace(-0.045, 0.045, 13)


def fk(B, L, q):
    th = np.cumsum(q, axis=-1)
    pts = [np.broadcast_to(np.array([-B, 0.0]), q.shape[:-1] + (2,))]
    for i in range(3):
        pts.append(pts[-1] + np.stack([np.sin(th[..., i]), np.cos(th[..., i])], -1) * L[i])
    return pts


def seg_dist(p, a, b):
    ab = b - a
    t = np.clip(((p - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0, 1)
    return np.linalg.norm(a + t[..., None] * ab - p, axis=-1)


def worst_push(B, L, c1, c2):
    """Worst push quality over the path, or None if contact or clearance fails somewhere."""
    q = np.stack([J0, np.full_like(J0, c1), np.full_like(J0, c2)], -1)
    P = fk(B, L, q)
    C = P[3]
    worst = np.inf
    for y in (0.045, 0.040):
        for x in XS:
            o = np.array([x, y])
            d = np.linalg.norm(C - o, axis=1) - REACH
            idx = np.flatnonzero((d[:-1] > 0) & (d[1:] <= 0))
            if len(idx) == 0:
                return None
            i = idx[0]
            clr = min(seg_dist(o, P[0][i], P[1][i]), seg_dist(o, P[1][i], P[2][i])) - 0.05
            if clr < 0.003:
                return None
            n = (o - C[i]) / np.linalg.norm(o - C[i])
            worst = min(worst, n[0])
    return worst


# (links L0, L1, Lt in m; the preset grasp's distal curls in deg) of models/hand.sdf and of the
# first design (links 70 / 40 mm), whose start grasp stalled at +14 mm.
THIS_HAND = ((0.09, 0.05, 0.035), (58.8, 60.9))
FIRST_DESIGN = ((0.07, 0.04, 0.035), (46.4, 58.6))


def start_grasp_reach(B=0.16, L=THIS_HAND[0], c=THIS_HAND[1], y_min=0.04):
    """Farthest object x that the pad of the start grasp's finger (distal joints braked at c)
    can still touch from the left, with the object no nearer the palm than y_min."""
    q = np.stack([J0, np.full_like(J0, np.deg2rad(c[0])), np.full_like(J0, np.deg2rad(c[1]))], -1)
    C = fk(B, L, q)[3]
    phi = np.deg2rad(np.linspace(-90, 90, 721))
    ox = C[:, None, 0] + REACH * np.cos(phi)[None]
    oy = C[:, None, 1] + REACH * np.sin(phi)[None]
    return float(np.max(np.where(oy >= y_min, ox, -np.inf)))


if __name__ == "__main__":
    for name, (L, c) in (("this hand, links 90/50 mm", THIS_HAND),
                         ("the first design, links 70/40 mm", FIRST_DESIGN)):
        print(f"start grasp of {name} (B = 0.16 m, distal {c[0]:.0f}/{c[1]:.0f} deg): object x "
              f"reachable up to {start_grasp_reach(L=L, c=c) * 1e3:.1f} mm (goal: +45 mm)")
    rows = []
    for B in (0.08, 0.09, 0.10, 0.11, 0.12, 0.13, 0.14, 0.16):
        for L in ((0.07, 0.04, 0.035), (0.06, 0.04, 0.035), (0.05, 0.04, 0.035),
                  (0.04, 0.04, 0.035), (0.03, 0.04, 0.035), (0.08, 0.04, 0.035)):
            for c1, c2 in itertools.product(np.deg2rad(np.arange(0, 91, 10)), repeat=2):
                w = worst_push(B, L, c1, c2)
                if w is not None:
                    rows.append((w, B, L, round(np.rad2deg(c1)), round(np.rad2deg(c2))))
    rows.sort(key=lambda r: -r[0])
    print("best designs (worst push quality, B, links, distal curls in deg):")
    for r in rows[:5]:
        print(f"  {r[0]:.2f}  B={r[1]:.2f}  L={r[2]}  curls={r[3]}/{r[4]}")
