"""Vectorized ray / primitive intersection: the project's one ray caster.

Used by the simulated ToF sensor (``sim.tof_range_true``) and by the particle filter's
expected readings. numpy (the filter's hot loop numba-compiled), no Drake at import time.

Conventions (Drake's):
  * Rays: origins ``o (...,3)`` and **unit** directions ``d (...,3)``, both in world W, metres.
  * Each shape has pose ``X_WG`` given as ``R_WG (...,3,3)`` and ``p_WG (...,3)``; all leading
    dimensions broadcast against the rays' (e.g. rays ``(1,8,3)`` vs poses ``(N,1,3,3)`` /
    ``(N,1,3)`` give results ``(N,8)``).
  * Geometry frame G at the shape's centre; cylinder and capsule axes along G's z; box given by
    full sizes (x, y, z); HalfSpace is the plane z = 0 of G with the solid below (z <= 0).
  * Return: distance t >= 0 [m] along the ray to the first hit with the *solid*; ``np.inf``
    where the ray misses. A ray whose origin is inside (or on the boundary of) a solid reports
    t = 0. Tangent (grazing) rays count as hits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Sequence

import numba
import numpy as np

__all__ = [
    "BeamTarget",
    "cast",
    "cone_directions",
    "ray_box",
    "ray_capsule",
    "ray_cylinder",
    "ray_halfspace",
    "ray_sphere",
    "ray_upright_cylinders",
    "shape_to_target",
]

# numba compilation of the hot loops: cached on disk, numpy's floating-point error model
# (x / 0 is inf or NaN, as in numpy), IEEE arithmetic (no fast-math: the same numbers as numpy).
NJIT = MappingProxyType(dict(cache=True, nogil=True, error_model="numpy"))

# Relative tolerance on the quadratic's discriminant so exactly tangent rays hit.
_TANGENT_RTOL = 1e-14


# --------------------------------------------------------------------------------------------
# Small helpers. Vectors are handled as 3-tuples of component arrays so that broadcasting
# (e.g. rays (1,8) against poses (N,1)) happens once per component, never on (...,3) stacks.
# Intervals are (t_in, t_out); an empty interval is (inf, -inf) or contains NaN (NaN compares
# False, so it reads as a miss in _first_hit).
# --------------------------------------------------------------------------------------------
def _arr(x: Any) -> np.ndarray:
    return np.asarray(x, dtype=float)


def _comps(x: Any) -> tuple:
    x = _arr(x)
    return x[..., 0], x[..., 1], x[..., 2]


def _col(R: Any, j: int) -> tuple:
    """Column j of R_WG (the G frame's j-th axis expressed in W) as components."""
    R = _arr(R)
    return R[..., 0, j], R[..., 1, j], R[..., 2, j]


def _sub(x: tuple, y: tuple) -> tuple:
    return x[0] - y[0], x[1] - y[1], x[2] - y[2]


def _dot(x: tuple, y: tuple, out=None, tmp=None) -> np.ndarray:
    """x . y for component tuples; with `out` and `tmp` buffers, computed in place."""
    if out is None:
        return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]
    np.multiply(x[0], y[0], out=out)
    out += np.multiply(x[1], y[1], out=tmp)
    out += np.multiply(x[2], y[2], out=tmp)
    return out


def _first_hit(t_in, t_out, inplace: bool = False) -> np.ndarray:
    """Distance to the first point of [t_in, t_out] with t >= 0 (0 if inside), inf if none.

    inplace=True overwrites t_in (an ndarray the caller owns).
    """
    t = np.maximum(t_in, 0.0, out=t_in) if inplace else np.asarray(np.maximum(t_in, 0.0))
    np.copyto(t, np.inf, where=~(t <= t_out))  # NaN-safe: NaN bounds read as a miss
    return t


def _slab_interval(o, d, half):
    """Interval of t with |o + t d| <= half along one axis (o, d componentwise arrays).

    d == 0 gives (-inf, inf) inside the slab and an empty or NaN interval outside.
    """
    inv = 1.0 / d
    ta = (-half - o) * inv
    tb = (half - o) * inv
    return np.minimum(ta, tb), np.maximum(ta, tb)


def _cylinder_interval(o: tuple, d: tuple, R, p: tuple, radius, length):
    """Interval of t inside the finite solid cylinder (world-frame formulation).

    Hot path of the particle filter, so written with a handful of reused buffers: fresh
    (N, M) temporaries cost more (allocation / page faults) than the arithmetic.
    """
    a = _col(R, 2)
    w = _sub(o, p)
    shape = np.broadcast_shapes(w[0].shape, d[0].shape, a[0].shape)
    wa, da, qb, qc, tmp = (np.empty(shape) for _ in range(5))
    _dot(w, a, wa, tmp)
    _dot(d, a, da, tmp)
    # Radial part |w_perp + t d_perp|^2 <= r^2 (d unit): qa t^2 + 2 qb t + qc <= 0, with
    # qa = 1 - da^2, qb = w.d - wa da, qc = w.w - wa^2 - r^2.
    _dot(w, d, qb, tmp)
    qb -= np.multiply(wa, da, out=tmp)
    _dot(w, w, qc, tmp)
    qc -= np.multiply(wa, wa, out=tmp)
    qc -= radius * radius
    if shape != () and w[0].shape == shape:  # reuse w's buffers once w is no longer needed
        qa, sq, r1 = w
    else:
        qa, sq, r1 = (np.empty(shape) for _ in range(3))
    np.multiply(da, da, out=qa)
    np.subtract(1.0, qa, out=qa)
    # qa ~ 0: ray parallel to the axis. Clamping keeps the discriminant's sign meaningful:
    # roots are +-huge if qc <= 0 (all t), NaN if qc > 0 (no t).
    np.maximum(qa, 1e-300, out=qa)
    # sqrt of the discriminant, with relative slack so exact tangents hit (NaN = miss).
    np.multiply(qb, qb, out=sq)
    sq *= 1.0 + _TANGENT_RTOL
    sq -= np.multiply(qa, qc, out=tmp)
    np.sqrt(sq, out=sq)
    inv = np.divide(1.0, qa, out=qa)
    r0 = np.negative(qb, out=tmp)
    r0 -= sq
    r0 *= inv
    np.subtract(sq, qb, out=r1)
    r1 *= inv
    # Axial slab |wa + t da| <= length / 2 (da == 0: all t inside the slab, none outside).
    h = 0.5 * length
    inv_z = np.divide(1.0, da, out=qb)
    ta = np.subtract(-h, wa, out=qc)
    ta *= inv_z
    tb = np.subtract(h, wa, out=sq)
    tb *= inv_z
    np.maximum(r0, np.minimum(ta, tb, out=da), out=r0)
    np.minimum(r1, np.maximum(ta, tb, out=wa), out=r1)
    return r0, r1


def _sphere_hit(o: tuple, d: tuple, p: tuple, radius) -> np.ndarray:
    w = _sub(o, p)
    b = _dot(w, d)
    c = _dot(w, w) - radius * radius
    sq = np.sqrt(b * b * (1.0 + _TANGENT_RTOL) - c)
    return _first_hit(-b - sq, sq - b)


_ERR = dict(divide="ignore", invalid="ignore", over="ignore")


# --------------------------------------------------------------------------------------------
# Primitive casts
# --------------------------------------------------------------------------------------------
def ray_sphere(o, d, p_WG, radius: float) -> np.ndarray:
    """First-hit distance [m] of rays (o, d) [W, m] with a solid sphere centred at p_WG [m]."""
    with np.errstate(**_ERR):
        return _sphere_hit(_comps(o), _comps(d), _comps(p_WG), radius)


def ray_cylinder(o, d, R_WG, p_WG, radius: float, length: float) -> np.ndarray:
    """First-hit distance [m] with a finite solid cylinder (axis G_z, caps at z = +-length/2)."""
    with np.errstate(**_ERR):
        t0, t1 = _cylinder_interval(_comps(o), _comps(d), R_WG, _comps(p_WG), radius, length)
        return _first_hit(t0, t1, inplace=True)


def ray_upright_cylinders(o, d, x, y, z, radius: float, length: float) -> np.ndarray:
    """First-hit distances (N, M) [m] of M rays (o, d (M, 3), W) with N solid cylinders whose
    axes are parallel to W's z, centred at (x[i], y[i], z) (x, y (N,), z a scalar).

    `ray_cylinder`'s arithmetic with R_WG = I, operation for operation (the same numbers),
    with what depends on the ray alone computed once per ray, in a compiled loop
    (`upright_cylinder_hits`). The particle filter's hot path: the result is a transposed
    view of an (M, N) array, so reductions over the rays are cheap."""
    o = np.ascontiguousarray(o, dtype=float).reshape(-1, 3)
    d = np.ascontiguousarray(d, dtype=float).reshape(-1, 3)
    x = np.ascontiguousarray(x, dtype=float).reshape(-1)
    y = np.ascontiguousarray(y, dtype=float).reshape(-1)
    t = np.empty((o.shape[0], x.shape[0]))
    upright_cylinder_hits(o, d, np.arange(o.shape[0]), x, y, float(z), float(radius),
                          float(length), t)
    return t.T


@numba.njit(**NJIT)
def _nan_max(a, b):
    """np.maximum for two floats (NaN if either is NaN)."""
    if a != a or b != b:
        return np.nan
    return a if a >= b else b


@numba.njit(**NJIT)
def _nan_min(a, b):
    """np.minimum for two floats (NaN if either is NaN)."""
    if a != a or b != b:
        return np.nan
    return a if a <= b else b


@numba.njit(**NJIT)
def upright_cylinder_hits(o, d, rays, x, y, z, radius, length, out):
    """out[k, i] = first-hit distance [m] (inf: miss) of ray rays[k] (o, d (M, 3)) with the
    upright cylinder at (x[i], y[i], z): `ray_upright_cylinders`' loop (see there)."""
    h = 0.5 * length
    rr = radius * radius
    slack = 1.0 + _TANGENT_RTOL
    n = x.shape[0]
    for k in range(rays.shape[0]):
        j = rays[k]
        o0, o1 = o[j, 0], o[j, 1]
        d0, d1, da = d[j, 0], d[j, 1], d[j, 2]
        w2 = o[j, 2] - z  # the axial offset, the same for every cylinder
        qa = 1.0 - da * da
        if not qa >= 1e-300:  # np.maximum(qa, 1e-300)
            qa = 1e-300 if qa == qa else qa
        inv = 1.0 / qa
        inv_z = 1.0 / da
        ta = (-h - w2) * inv_z
        tb = (h - w2) * inv_z
        lo_ax, hi_ax = _nan_min(ta, tb), _nan_max(ta, tb)
        c_wd = w2 * da
        c_ww = w2 * w2
        for i in range(n):
            w0 = o0 - x[i]
            w1 = o1 - y[i]
            # Radial part |w_xy + t d_xy|^2 <= r^2: qa t^2 + 2 qb t + qc <= 0, summed as
            # ray_cylinder sums it (w.d - wa da; the same rounding).
            qb = w0 * d0
            qb += w1 * d1
            qb += c_wd
            qb -= c_wd
            qc = w0 * w0
            qc += w1 * w1
            qc += c_ww
            qc -= c_ww
            qc -= rr
            sq = qb * qb
            sq *= slack
            sq -= qa * qc
            sq = math.sqrt(sq) if sq >= 0.0 else np.nan
            r0 = -qb
            r0 -= sq
            r0 *= inv
            r1 = sq - qb
            r1 *= inv
            r0 = _nan_max(r0, lo_ax)
            r1 = _nan_min(r1, hi_ax)
            t = _nan_max(r0, 0.0)
            out[k, i] = t if t <= r1 else np.inf


@numba.njit(**NJIT)
def _hit(t_in, t_out):
    """`_first_hit` for one interval."""
    t = _nan_max(t_in, 0.0)
    return t if t <= t_out else np.inf


@numba.njit(**NJIT)
def _box_hit(o, d, R, p, half):
    """First hit of ray (o, d) (3,) with the box at (R (3, 3), p (3,)) of half sizes half (3,):
    the slab method in the box frame, `ray_box`'s arithmetic operation for operation."""
    t_in, t_out = -np.inf, np.inf
    for i in range(3):
        ob = R[0, i] * (o[0] - p[0])
        ob += R[1, i] * (o[1] - p[1])
        ob += R[2, i] * (o[2] - p[2])
        db = R[0, i] * d[0]
        db += R[1, i] * d[1]
        db += R[2, i] * d[2]
        inv = 1.0 / db
        ta = (-half[i] - ob) * inv
        tb = (half[i] - ob) * inv
        if i == 0:
            t_in, t_out = _nan_min(ta, tb), _nan_max(ta, tb)
        else:
            t_in, t_out = _nan_max(t_in, _nan_min(ta, tb)), _nan_min(t_out, _nan_max(ta, tb))
    return _hit(t_in, t_out)


@numba.njit(**NJIT)
def _cylinder_hit(o, d, R, p, radius, length):
    """First hit of ray (o, d) (3,) with the solid cylinder at (R (3, 3), p (3,)) (axis R's
    z): `_cylinder_interval` and `_first_hit`, operation for operation."""
    w0, w1, w2 = o[0] - p[0], o[1] - p[1], o[2] - p[2]
    a0, a1, a2 = R[0, 2], R[1, 2], R[2, 2]
    wa = w0 * a0
    wa += w1 * a1
    wa += w2 * a2
    da = d[0] * a0
    da += d[1] * a1
    da += d[2] * a2
    qb = w0 * d[0]
    qb += w1 * d[1]
    qb += w2 * d[2]
    qb -= wa * da
    qc = w0 * w0
    qc += w1 * w1
    qc += w2 * w2
    qc -= wa * wa
    qc -= radius * radius
    qa = 1.0 - da * da
    qa = _nan_max(qa, 1e-300)
    sq = qb * qb
    sq *= 1.0 + _TANGENT_RTOL
    sq -= qa * qc
    sq = math.sqrt(sq) if sq >= 0.0 else np.nan
    inv = 1.0 / qa
    r0 = -qb
    r0 -= sq
    r0 *= inv
    r1 = sq - qb
    r1 *= inv
    h = 0.5 * length
    inv_z = 1.0 / da
    ta = (-h - wa) * inv_z
    tb = (h - wa) * inv_z
    return _hit(_nan_max(r0, _nan_min(ta, tb)), _nan_min(r1, _nan_max(ta, tb)))


@numba.njit(**NJIT)
def nearest_box_cylinder_hits(o, d, R, p, is_box, dims, excluded):
    """Nearest hit (M,) [m] (inf: none) of rays (o, d (M, 3)) with K boxes and cylinders at
    (R (K, 3, 3), p (K, 3)): is_box (K,) bool, dims (K, 3) (box: full sizes; cylinder:
    radius, length), excluded (K, M) bool: target k ignored by ray m. The same numbers as
    `ray_box` / `ray_cylinder` per pair."""
    m, k_n = o.shape[0], R.shape[0]
    out = np.full(m, np.inf)
    half = np.empty(3)
    for j in range(m):
        for k in range(k_n):
            if excluded[k, j]:
                continue
            if is_box[k]:
                for i in range(3):
                    half[i] = 0.5 * dims[k, i]
                t = _box_hit(o[j], d[j], R[k], p[k], half)
            else:
                t = _cylinder_hit(o[j], d[j], R[k], p[k], dims[k, 0], dims[k, 1])
            if t < out[j]:
                out[j] = t
    return out


def ray_box(o, d, R_WG, p_WG, size_xyz) -> np.ndarray:
    """First-hit distance [m] with a solid box of full sizes (x, y, z) [m] (slab method)."""
    half = 0.5 * _arr(size_xyz)
    o, d = _comps(o), _comps(d)
    with np.errstate(**_ERR):
        w = _sub(o, _comps(p_WG))
        lo = hi = None
        for j in range(3):
            a = _col(R_WG, j)
            s0, s1 = _slab_interval(_dot(w, a), _dot(d, a), half[j])
            lo = s0 if lo is None else np.maximum(lo, s0)
            hi = s1 if hi is None else np.minimum(hi, s1)
        return _first_hit(lo, hi)


def ray_capsule(o, d, R_WG, p_WG, radius: float, length: float) -> np.ndarray:
    """First-hit distance [m] with a solid capsule: a cylinder of `length` along G_z plus
    hemispherical ends of `radius` centred at z = +-length/2 (Drake's Capsule)."""
    o, d, p = _comps(o), _comps(d), _comps(p_WG)
    a = _col(R_WG, 2)
    h = 0.5 * length
    top = tuple(pi + h * ai for pi, ai in zip(p, a))
    bot = tuple(pi - h * ai for pi, ai in zip(p, a))
    with np.errstate(**_ERR):
        t = _first_hit(*_cylinder_interval(o, d, R_WG, p, radius, length))
        t = np.minimum(t, _sphere_hit(o, d, top, radius))
        return np.minimum(t, _sphere_hit(o, d, bot, radius))


def ray_halfspace(o, d, R_WG, p_WG) -> np.ndarray:
    """First-hit distance [m] with Drake's HalfSpace: the solid z <= 0 of frame G."""
    n = _col(R_WG, 2)
    o, d = _comps(o), _comps(d)
    with np.errstate(**_ERR):
        h = _dot(_sub(o, _comps(p_WG)), n)
        dn = _dot(d, n)
        t = np.where(dn < 0.0, -h / dn, np.inf)
        return np.where(h <= 0.0, 0.0, t)


# --------------------------------------------------------------------------------------------
# Scene abstraction
# --------------------------------------------------------------------------------------------
_DIMS = MappingProxyType(
    {"sphere": 1, "cylinder": 2, "box": 3, "capsule": 2, "halfspace": 0}
)


@dataclass(frozen=True)
class BeamTarget:
    """A shape a beam can hit.

    kind: 'sphere' | 'cylinder' | 'box' | 'capsule' | 'halfspace'.
    dims [m]: sphere (radius,), cylinder/capsule (radius, length), box (x, y, z) full sizes,
        halfspace ().
    group: id used to exclude targets from some beams (e.g. the beam's own fingertip body).
    """

    kind: str
    dims: tuple = ()
    group: int = 0

    def __post_init__(self) -> None:
        if self.kind not in _DIMS:
            raise ValueError(f"BeamTarget kind {self.kind!r} not in {sorted(_DIMS)}")
        dims = tuple(float(x) for x in self.dims)
        if len(dims) != _DIMS[self.kind]:
            raise ValueError(
                f"BeamTarget {self.kind!r} needs {_DIMS[self.kind]} dims, got {self.dims!r}"
            )
        if any(not np.isfinite(x) or x < 0.0 for x in dims):
            raise ValueError(f"BeamTarget {self.kind!r} dims must be finite and >= 0: {dims}")
        object.__setattr__(self, "dims", dims)


def _cast_one(o, d, target: BeamTarget, R, p) -> np.ndarray:
    k, dims = target.kind, target.dims
    if k == "sphere":
        return ray_sphere(o, d, p, dims[0])
    if k == "cylinder":
        return ray_cylinder(o, d, R, p, dims[0], dims[1])
    if k == "box":
        return ray_box(o, d, R, p, dims)
    if k == "capsule":
        return ray_capsule(o, d, R, p, dims[0], dims[1])
    return ray_halfspace(o, d, R, p)


def cast(
    o,
    d,
    targets: Sequence[BeamTarget],
    R_WG: Sequence[Any],
    p_WG: Sequence[Any],
    exclude_group=None,
) -> np.ndarray:
    """Nearest-hit distance [m] of rays (o, d) [W] over several targets; inf where all miss.

    R_WG[k] (...,3,3) and p_WG[k] (...,3) are the pose of targets[k] (lists, or arrays whose
    leading axis indexes the targets). exclude_group: None, an int, or an int array
    broadcastable against the rays' leading shape (one group per ray); a target whose group
    equals a ray's exclude_group is ignored for that ray.
    """
    o, d = _arr(o), _arr(d)
    if len(R_WG) != len(targets) or len(p_WG) != len(targets):
        raise ValueError(
            f"cast: {len(targets)} targets but {len(R_WG)} rotations / {len(p_WG)} positions"
        )
    excl = None if exclude_group is None else np.asarray(exclude_group)
    best = np.full(np.broadcast_shapes(o.shape[:-1], d.shape[:-1]), np.inf)
    for tgt, R, p in zip(targets, R_WG, p_WG):
        t = _cast_one(o, d, tgt, R, p)
        if excl is not None:
            t = np.where(excl == tgt.group, np.inf, t)
        best = np.minimum(best, t)
    return best


def shape_to_target(shape, group: int = 0) -> BeamTarget:
    """Convert a ``pydrake.geometry`` Shape (Sphere, Cylinder, Box, Capsule, HalfSpace)."""
    from pydrake.geometry import Box, Capsule, Cylinder, HalfSpace, Sphere

    if isinstance(shape, Sphere):
        return BeamTarget("sphere", (shape.radius(),), group)
    if isinstance(shape, Cylinder):
        return BeamTarget("cylinder", (shape.radius(), shape.length()), group)
    if isinstance(shape, Box):
        return BeamTarget("box", (shape.width(), shape.depth(), shape.height()), group)
    if isinstance(shape, Capsule):
        return BeamTarget("capsule", (shape.radius(), shape.length()), group)
    if isinstance(shape, HalfSpace):
        return BeamTarget("halfspace", (), group)
    raise TypeError(
        f"shape_to_target: unsupported shape {type(shape).__name__} "
        "(supported: Sphere, Cylinder, Box, Capsule, HalfSpace)"
    )


# --------------------------------------------------------------------------------------------
# Conic field of view
# --------------------------------------------------------------------------------------------
def _ring_sizes(n_off_axis: int, n_rings: int) -> list[int]:
    """Split n_off_axis rays over n_rings rings proportionally to ring radius (k = 1..K)."""
    k = np.arange(1, n_rings + 1, dtype=float)
    share = n_off_axis * k / k.sum()
    sizes = np.floor(share).astype(int)
    rem = n_off_axis - sizes.sum()
    order = np.argsort(-(share - sizes), kind="stable")
    sizes[order[:rem]] += 1
    return [int(s) for s in sizes]


def cone_directions(d, half_angle: float, n_rays: int, n_rings: int | None = None) -> np.ndarray:
    """Unit directions (..., n_rays, 3) sampling a cone of `half_angle` [rad] about unit d.

    Ray 0 is the axis d itself; the other n_rays - 1 lie on K rings at polar angles
    half_angle * k / K (k = 1..K, so the outermost ring is on the cone surface), with ring k
    holding rays proportional to k. K defaults to round(sqrt((n_rays-1)/6)) >= 1 (6, 12, 18, ...
    rays per ring for n_rays = 7, 19, 37). Consecutive rings are rotated by half a step.
    Approximate the conic field of view as "nearest hit among the rays wins".
    """
    d = _arr(d)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    if n_rays < 1:
        raise ValueError(f"cone_directions: n_rays must be >= 1, got {n_rays}")
    if n_rays == 1:
        return d[..., None, :].copy()
    m = n_rays - 1
    if n_rings is None:
        n_rings = max(1, int(round(np.sqrt(m / 6.0))))
    n_rings = min(n_rings, m)
    # Orthonormal basis (u, v) perpendicular to d.
    helper = np.where(
        (np.abs(d[..., 0]) < 0.9)[..., None], np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    )
    u = np.cross(d, helper)
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    v = np.cross(d, u)
    polar, azim = [], []
    for k, size in enumerate(_ring_sizes(m, n_rings), start=1):
        phase = 0.5 * (k % 2 == 0)
        polar.append(np.full(size, half_angle * k / n_rings))
        azim.append(2.0 * np.pi * (np.arange(size) + phase) / size)
    th = np.concatenate([[0.0], *polar])
    ph = np.concatenate([[0.0], *azim])
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    cp, sp = np.cos(ph)[:, None], np.sin(ph)[:, None]
    dirs = c * d[..., None, :] + s * (cp * u[..., None, :] + sp * v[..., None, :])
    return dirs / np.linalg.norm(dirs, axis=-1, keepdims=True)
