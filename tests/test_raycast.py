"""Closed-form checks of drake_hand.geometry.raycast (distances in m)."""

import numpy as np
import pytest

from drake_hand.geometry.raycast import (
    BeamTarget,
    cast,
    cone_directions,
    ray_box,
    ray_capsule,
    ray_cylinder,
    ray_halfspace,
    ray_sphere,
    shape_to_target,
)

I3 = np.eye(3)
Z3 = np.zeros(3)
X, Y, Z = np.eye(3)


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


# ---------------------------------------------------------------------------- cylinder
R_CYL, L_CYL = 0.04, 0.14


def cyl(o, d, R=I3, p=Z3):
    return ray_cylinder(np.asarray(o, float), np.asarray(d, float), R, p, R_CYL, L_CYL)


def test_cylinder_side_head_on():
    assert cyl([-0.2, 0, 0], X) == pytest.approx(0.2 - R_CYL, abs=1e-12)
    assert cyl([0, 0.3, 0.05], -Y) == pytest.approx(0.3 - R_CYL, abs=1e-12)


@pytest.mark.parametrize("e", [0.0, 0.01, 0.025, 0.039])
def test_cylinder_offset_hit(e):
    D = 0.15
    assert cyl([-D, e, 0.0], X) == pytest.approx(D - np.sqrt(R_CYL**2 - e**2), abs=1e-12)


def test_cylinder_tangent_hits():
    # Grazing the side: touches at x = 0.
    assert cyl([-0.15, R_CYL, 0.0], X) == pytest.approx(0.15, abs=1e-6)
    # Ray from a point at distance D from the axis, tangent to the circle: t = sqrt(D^2 - r^2).
    D = 0.1
    phi = np.arcsin(R_CYL / D)
    o = np.array([-D, 0.0, 0.0])
    d = np.array([np.cos(phi), np.sin(phi), 0.0])
    assert cyl(o, d) == pytest.approx(np.sqrt(D**2 - R_CYL**2), abs=1e-6)


def test_cylinder_misses():
    assert cyl([-0.15, R_CYL + 1e-6, 0.0], X) == np.inf
    assert cyl([-0.15, 0.0, 0.0], -X) == np.inf  # pointing away
    assert cyl([-0.15, 0.0, 0.0701], X) == np.inf  # above the top cap plane
    assert cyl([0.1, 0.0, 0.0], Z) == np.inf  # parallel to the axis, outside


def test_cylinder_caps():
    assert cyl([0.01, 0.02, 0.5], -Z) == pytest.approx(0.5 - L_CYL / 2, abs=1e-12)
    assert cyl([0.0, 0.0, -0.3], Z) == pytest.approx(0.3 - L_CYL / 2, abs=1e-12)
    # Oblique ray through the top cap rim region: enters through the cap plane.
    o = np.array([0.0, 0.0, 0.2])
    d = unit([0.1, 0.0, -1.0])
    t_cap = (0.2 - 0.07) / (-d[2])
    assert o[0] + t_cap * d[0] < R_CYL
    assert cyl(o, d) == pytest.approx(t_cap, abs=1e-12)


def test_cylinder_rotated_and_translated():
    # Axis along world x (rotate G_z -> W_x), centre at (0, 0.5, 0).
    R = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], float)
    p = np.array([0.0, 0.5, 0.0])
    assert cyl([0.0, 0.0, 0.0], Y, R, p) == pytest.approx(0.5 - R_CYL, abs=1e-12)
    assert cyl([-0.5, 0.5, 0.0], X, R, p) == pytest.approx(0.5 - L_CYL / 2, abs=1e-12)


def test_cylinder_inside_is_zero():
    assert cyl([0.01, 0.0, 0.0], X) == 0.0
    assert cyl([0.0, 0.0, 0.0], Z) == 0.0


# ---------------------------------------------------------------------------- box
SIZE = np.array([0.2, 0.4, 0.6])


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("sign", [-1.0, 1.0])
def test_box_each_axis(axis, sign):
    o = np.zeros(3)
    o[axis] = sign * 2.0
    d = np.zeros(3)
    d[axis] = -sign
    assert ray_box(o, d, I3, Z3, SIZE) == pytest.approx(2.0 - SIZE[axis] / 2, abs=1e-12)


def test_box_rotated():
    # 45 deg about z: the corner at x = sqrt(0.1^2 + 0.2^2)... use a cube for a clean corner.
    s = 0.2
    R = rot_z(np.pi / 4)
    t = ray_box([1.0, 0, 0], -X, R, Z3, [s, s, s])
    assert t == pytest.approx(1.0 - s / np.sqrt(2), abs=1e-12)
    # Rotated and translated: face along the rotated x axis.
    p = np.array([0.3, -0.2, 0.1])
    n = R[:, 0]
    o = p + 1.0 * n
    assert ray_box(o, -n, R, p, SIZE) == pytest.approx(1.0 - SIZE[0] / 2, abs=1e-12)


def test_box_miss_and_inside_and_parallel():
    assert ray_box([1.0, 0.21, 0.0], -X, I3, Z3, SIZE) == np.inf
    assert ray_box([1.0, 0.0, 0.0], X, I3, Z3, SIZE) == np.inf
    assert ray_box([0.05, 0.1, -0.2], unit([1, 2, 3]), I3, Z3, SIZE) == 0.0
    # Parallel to the x slabs, inside them in y / z.
    assert ray_box([-1.0, 0.1, 0.2], X, I3, Z3, SIZE) == pytest.approx(0.9, abs=1e-12)


# ---------------------------------------------------------------------------- sphere
def test_sphere():
    p = np.array([0.1, 0.2, 0.3])
    assert ray_sphere(p - [0.5, 0, 0], X, p, 0.1) == pytest.approx(0.4, abs=1e-12)
    e = 0.06
    assert ray_sphere(p + [-0.5, e, 0], X, p, 0.1) == pytest.approx(
        0.5 - np.sqrt(0.01 - e**2), abs=1e-12
    )
    assert ray_sphere(p + [-0.5, 0.1001, 0], X, p, 0.1) == np.inf
    assert ray_sphere(p - [0.5, 0, 0], -X, p, 0.1) == np.inf
    assert ray_sphere(p + [0.05, 0, 0], X, p, 0.1) == 0.0


# ---------------------------------------------------------------------------- capsule
def test_capsule():
    r, L = 0.03, 0.1
    # Side: like a cylinder.
    assert ray_capsule([-0.2, 0, 0.02], X, I3, Z3, r, L) == pytest.approx(0.2 - r, abs=1e-12)
    # Along the axis: hemisphere tip at z = L/2 + r.
    assert ray_capsule([0, 0, 0.5], -Z, I3, Z3, r, L) == pytest.approx(0.5 - L / 2 - r, abs=1e-12)
    # Beyond the cylinder's end, offset e: hits the hemisphere, t = D - sqrt(r^2 - e^2).
    e, z = 0.01, L / 2 + 0.02  # a point above the end plane
    t = ray_capsule([-0.2, 0, z], X, I3, Z3, r, L)
    dz = z - L / 2
    assert t == pytest.approx(0.2 - np.sqrt(r**2 - dz**2), abs=1e-12)
    assert ray_capsule([-0.2, e, L / 2 + r + 1e-4], X, I3, Z3, r, L) == np.inf
    # Rotated: axis along world y, centre at (0, 1, 0).
    R = rot_x(-np.pi / 2)
    assert np.allclose(R[:, 2], Y)
    p = np.array([0.0, 1.0, 0.0])
    assert ray_capsule([0, 0, 0], Y, R, p, r, L) == pytest.approx(1 - L / 2 - r, abs=1e-12)
    assert ray_capsule(p + [0, 0.07, 0], X, R, p, r, L) == 0.0  # inside a hemisphere


# ---------------------------------------------------------------------------- halfspace
def test_halfspace():
    assert ray_halfspace([0, 0, 0.5], -Z, I3, Z3) == pytest.approx(0.5)
    d = unit([1, 0, -1])
    assert ray_halfspace([0, 0, 0.5], d, I3, Z3) == pytest.approx(0.5 * np.sqrt(2))
    assert ray_halfspace([0, 0, 0.5], Z, I3, Z3) == np.inf
    assert ray_halfspace([0, 0, 0.5], X, I3, Z3) == np.inf
    assert ray_halfspace([0, 0, -0.1], Z, I3, Z3) == 0.0
    # Tilted plane through (0, 0, 1) with normal W_y: solid is y <= 0.
    R = rot_x(-np.pi / 2)
    assert ray_halfspace([0, 2.0, 0], -Y, R, [0, 0, 1.0]) == pytest.approx(2.0)


# ---------------------------------------------------------------------------- broadcasting
def test_broadcast_particles_by_beams():
    rng = np.random.default_rng(3)
    N, M = 50, 8
    o = rng.normal(size=(1, M, 3)) * 0.1
    d = rng.normal(size=(1, M, 3))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    R = np.stack([rot_z(a) @ rot_x(b) for a, b in rng.uniform(-3, 3, (N, 2))])[:, None]
    p = rng.normal(size=(N, 1, 3)) * 0.03
    funcs = {
        "cyl": lambda o, d, R, p: ray_cylinder(o, d, R, p, 0.04, 0.14),
        "box": lambda o, d, R, p: ray_box(o, d, R, p, [0.05, 0.08, 0.1]),
        "cap": lambda o, d, R, p: ray_capsule(o, d, R, p, 0.03, 0.1),
        "hs": ray_halfspace,
        "sph": lambda o, d, R, p: ray_sphere(o, d, p, 0.04),
    }
    for name, f in funcs.items():
        T = f(o, d, R, p)
        assert T.shape == (N, M), name
        for i in (0, 7, 31):
            for j in range(M):
                assert T[i, j] == f(o[0, j], d[0, j], R[i, 0], p[i, 0]) or (
                    np.isclose(T[i, j], f(o[0, j], d[0, j], R[i, 0], p[i, 0]), atol=1e-12)
                ), name
        assert np.isfinite(T).any() and np.isinf(T).any() or name == "hs"


def test_cast_min_over_targets_and_exclude_group():
    targets = [
        BeamTarget("cylinder", (0.04, 0.14), group=0),
        BeamTarget("box", (0.02, 0.02, 0.02), group=1),
        BeamTarget("halfspace", (), group=2),
    ]
    R = [I3, I3, I3]
    p = [np.array([0.5, 0, 0.1]), np.array([0.2, 0, 0.1]), np.array([0, 0, 0.0])]
    o = np.array([[0.0, 0.0, 0.1], [0.0, 0.0, 0.1]])
    d = np.array([X, -Z])
    t = cast(o, d, targets, R, p)
    assert t == pytest.approx([0.19, 0.1])
    t = cast(o, d, targets, R, p, exclude_group=1)
    assert t == pytest.approx([0.46, 0.1])
    # Per-ray groups: ray 0 excludes the cylinder (0), ray 1 the table (2).
    t = cast(o, d, targets, R, p, exclude_group=np.array([0, 2]))
    assert t[0] == pytest.approx(0.19) and t[1] == np.inf
    # Broadcast with per-particle poses for the first target.
    pN = np.array([[0.5, 0, 0.1], [0.3, 0, 0.1]])[:, None, :]
    t = cast(o[None], d[None], targets[:1], [I3], [pN])
    assert t.shape == (2, 2) and t[:, 0] == pytest.approx([0.46, 0.26])
    assert cast(o, d, [], [], []).shape == (2,)


def test_beam_target_validation():
    with pytest.raises(ValueError):
        BeamTarget("cone", (1.0,))
    with pytest.raises(ValueError):
        BeamTarget("box", (1.0, 2.0))


def test_shape_to_target():
    from pydrake.geometry import Box, Capsule, Convex, Cylinder, HalfSpace, Sphere

    assert shape_to_target(Sphere(0.1)) == BeamTarget("sphere", (0.1,))
    assert shape_to_target(Cylinder(0.04, 0.14), group=3) == BeamTarget(
        "cylinder", (0.04, 0.14), 3
    )
    assert shape_to_target(Box(0.1, 0.2, 0.3)).dims == (0.1, 0.2, 0.3)
    assert shape_to_target(Capsule(0.02, 0.1)).kind == "capsule"
    assert shape_to_target(HalfSpace()).kind == "halfspace"
    with pytest.raises(TypeError, match="Convex"):
        shape_to_target(Convex("nonexistent.obj"))


# ---------------------------------------------------------------------------- cone
@pytest.mark.parametrize("n_rays", [1, 7, 13, 19])
def test_cone_directions(n_rays):
    half = np.deg2rad(12.5)
    axes = np.array([X, unit([1, 2, 3]), -Z, unit([0.0, 1e-9, 1.0])])[:, None, :]  # (4,1,3)
    dirs = cone_directions(axes, half, n_rays)
    assert dirs.shape == (4, 1, n_rays, 3)
    assert np.allclose(np.linalg.norm(dirs, axis=-1), 1.0)
    ang = np.arccos(np.clip(np.einsum("...ki,...i->...k", dirs, axes), -1, 1))
    assert np.allclose(dirs[..., 0, :], axes)
    assert np.all(ang <= half + 1e-12)
    if n_rays > 1:
        assert np.allclose(ang.max(axis=-1), half)  # outer ring on the cone surface
        # Rays on the outer ring are spread around the axis (their mean lies on it).
        outer = np.isclose(ang[0, 0], half)
        mean = dirs[0, 0][outer].mean(axis=0)
        assert np.allclose(np.cross(mean, axes[0, 0]), 0.0, atol=1e-12)


# ---------------------------------------------------------------------------- SDF cross-check
def _sdf_local(kind, q, dims):
    if kind == "sphere":
        return np.linalg.norm(q, axis=-1) - dims[0]
    if kind == "capsule":
        r, L = dims
        c = np.zeros_like(q)
        c[..., 2] = np.clip(q[..., 2], -L / 2, L / 2)
        return np.linalg.norm(q - c, axis=-1) - r
    if kind == "cylinder":
        r, L = dims
        e = np.stack([np.linalg.norm(q[..., :2], axis=-1) - r, np.abs(q[..., 2]) - L / 2], -1)
    else:  # box
        e = np.abs(q) - np.asarray(dims) / 2
    return np.linalg.norm(np.maximum(e, 0), axis=-1) + np.minimum(e.max(-1), 0)


@pytest.mark.parametrize(
    "kind,dims",
    [("sphere", (0.05,)), ("cylinder", (0.04, 0.14)), ("box", (0.05, 0.1, 0.07)),
     ("capsule", (0.03, 0.08))],
)
def test_random_rays_against_sdf(kind, dims):
    """Hit points lie on the surface and nothing along the ray before them is inside."""
    rng = np.random.default_rng(7)
    n = 400
    R = rot_z(0.7) @ rot_x(0.4)
    p = np.array([0.01, -0.02, 0.03])
    o = p + rng.normal(size=(n, 3)) * 0.1
    aim = p + rng.normal(size=(n, 3)) * 0.04  # many rays aim near the shape
    d = aim - o
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    t = cast(o, d, [BeamTarget(kind, dims)], [R], [p])
    sdf = lambda x: _sdf_local(kind, (x - p) @ R, dims)  # noqa: E731
    s = np.linspace(0.0, 0.6, 3001)
    pts = o[:, None, :] + s[None, :, None] * d[:, None, :]
    vals = sdf(pts)
    inside0 = sdf(o) <= 0
    assert np.all(t[inside0] == 0.0)
    hit = np.isfinite(t) & ~inside0
    assert hit.sum() > 50 and (~np.isfinite(t)).sum() > 20
    on = sdf(o[hit] + t[hit, None] * d[hit])
    assert np.all(np.abs(on) < 1e-9)
    before = s[None, :] < t[:, None] - 1e-9
    assert np.all(vals[before & ~inside0[:, None]] > -1e-9)
