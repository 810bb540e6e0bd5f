"""Direction rules of the spread and tumble primitives (thesis 2.5.2, Fig. 2.10).

Pure functions of point arrays, no simulator. The rule, for both primitives:
push along an axis in the direction where the point cloud around the pushed
object (spread: the brick B with most neighbours; tumble: the topmost brick's
centroid p) extends *less*, because the region's boundary is closer there and
a small motion takes the object away from the others::

    >>> import numpy as np
    >>> pts = np.array([[0.0, 0.0, 0.01], [0.10, 0.0, 0.01], [0.02, 0.0, 0.01]])
    >>> smaller_extent_direction(pts, center=(0.02, 0.0), axis="x")   # 0.02 behind, 0.08 ahead
    -1
    >>> spread_directions(pts, center=(0.02, 0.0))
    (-1, 1)

``axis`` is ``"x"`` (0) or ``"y"`` (1); a direction is ``+1`` or ``-1`` along it.
"""

from __future__ import annotations

import numpy as np

from bt_clutter.domain.vectors import Point

AXES = {"x": 0, "y": 1}


def _axis(axis: str | int) -> int:
    if isinstance(axis, str):
        if axis not in AXES:
            raise ValueError(f"axis must be 'x' or 'y', not {axis!r}")
        return AXES[axis]
    if axis not in (0, 1):
        raise ValueError(f"axis must be 0 or 1, not {axis!r}")
    return int(axis)


def _xy(points: np.ndarray) -> np.ndarray:
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] < 2:
        raise ValueError(f"expected an (N, 2) or (N, 3) array of points, got shape {pts.shape}")
    return pts[:, :2]


def extents_along(points: np.ndarray, center: Point, axis: str | int,
                  band: float | None = None) -> tuple[float, float]:
    """How far the cloud reaches from ``center`` towards ``-axis`` and ``+axis`` (both >= 0).

    ``band``: only points within this distance of ``center`` across the axis
    count (the neighbourhood "around" the object); ``None`` uses every point,
    i.e. the distances to the region's bounding box (thesis Fig. 2.10a). When
    the band holds no point the whole cloud is used.
    """
    a = _axis(axis)
    pts = _xy(points)
    c = np.asarray(center, dtype=float)[:2]
    if len(pts) == 0:
        return 0.0, 0.0
    if band is not None:
        near = np.abs(pts[:, 1 - a] - c[1 - a]) <= band
        if near.any():
            pts = pts[near]
    coord = pts[:, a]
    return max(0.0, float(c[a] - coord.min())), max(0.0, float(coord.max() - c[a]))


def smaller_extent_direction(points: np.ndarray, center: Point, axis: str | int,
                             band: float | None = None) -> int:
    """``+1`` or ``-1``: the direction along ``axis`` in which the cloud extends less from
    ``center``. Ties go away from the cloud's mean, then to ``+1``."""
    neg, pos = extents_along(points, center, axis, band)
    if abs(neg - pos) > 1e-9:
        return 1 if pos < neg else -1
    pts = _xy(points)
    if len(pts):
        a = _axis(axis)
        mean = float(pts[:, a].mean())
        c = float(np.asarray(center, dtype=float)[a])
        if abs(c - mean) > 1e-9:
            return 1 if c > mean else -1
    return 1


def spread_directions(points: np.ndarray, center: Point,
                      band: float | None = None) -> tuple[int, int]:
    """Spread (thesis Fig. 2.10a): directions along X and along Y to push the brick at ``center``."""
    return (smaller_extent_direction(points, center, "x", band),
            smaller_extent_direction(points, center, "y", band))


def tumble_direction(points: np.ndarray, center: Point, axis: str | int = "x",
                     band: float | None = None) -> int:
    """Tumble (thesis Fig. 2.10b): direction along ``axis`` to sweep through the pile at ``center``."""
    return smaller_extent_direction(points, center, axis, band)


def unit(axis: str | int, sign: int) -> np.ndarray:
    """The (2,) unit vector of direction ``sign`` along ``axis``."""
    v = np.zeros(2)
    v[_axis(axis)] = 1.0 if sign >= 0 else -1.0
    return v


def quadrant_masks(points: np.ndarray, center: Point | None = None) -> list[np.ndarray]:
    """Split a cloud into four quadrants about ``center`` (default: its bounding-box centre).

    Returns four boolean masks in the order (-x,-y), (+x,-y), (-x,+y), (+x,+y);
    every point is in exactly one (thesis: large cluttered regions are spread
    quadrant by quadrant).
    """
    pts = _xy(points)
    if center is None:
        c = (pts.min(0) + pts.max(0)) / 2.0 if len(pts) else np.zeros(2)
    else:
        c = np.asarray(center, dtype=float)[:2]
    px = pts[:, 0] >= c[0]
    py = pts[:, 1] >= c[1]
    return [~px & ~py, px & ~py, ~px & py, px & py]


def keep_inside(point: Point, axis: str | int, sign: int, distance: float,
                lo: Point, hi: Point, *, margin: float = 0.0,
                radius: float | None = None,
                origin: Point = (0.0, 0.0)) -> int:
    """``sign``, or its opposite when moving ``point`` by ``distance`` along it would leave
    the allowed area while the opposite would not.

    The allowed area is the box ``[lo, hi]`` (xy) and, when ``radius`` is given, the disc
    of that radius about ``origin`` (the robot base: the arm's reach is radial, so the
    box's far corners are barely reachable). ``margin`` is added to ``distance`` for the
    check: a push also drives whatever lies ahead of the pushed brick (and the brick's
    own front) beyond the fingers' end point, and those bricks must stay reachable too.

    The thesis' rule alone pushes bricks at the far edge of a pile further away,
    out of the arm's reach, where they are lost; the area is what the arm can
    still pick from (``sim.layout.WORK_AREA_MIN/MAX``, ``PUSH_RADIUS``), known a priori.

    >>> keep_inside((0.66, 0.0), "x", +1, 0.05, (0.32, -0.23), (0.68, 0.23))
    -1
    >>> keep_inside((0.60, 0.20), "x", +1, 0.03, (0.32, -0.23), (0.68, 0.23), radius=0.66)
    -1
    """
    a = _axis(axis)
    c = np.asarray(point, dtype=float)[:2]
    o = np.asarray(origin, dtype=float)[:2]

    def inside(s: int) -> bool:
        v = c + unit(a, s) * (float(distance) + float(margin))
        in_box = float(lo[a]) <= float(v[a]) <= float(hi[a])
        return in_box and (radius is None or float(np.linalg.norm(v - o)) <= float(radius))

    if not inside(sign) and inside(-sign):
        return -sign
    return sign


def away_from_edge(points: np.ndarray, axis: str | int, sign: int, lo: Point, hi: Point,
                   margin: float) -> int:
    """``sign``, or its opposite when the region's cloud already reaches within ``margin``
    of the allowed box's edge in direction ``sign`` and not in the opposite one.

    :func:`keep_inside` checks the pushed brick; a push into a pile also shoves the
    pile's far bricks, which at 857 bricks/m² sat 4 cm beyond the work area and went
    over the table's near edge (7 cm beyond it). Deviation from the thesis' rule,
    which looks at the pile's shape only.

    >>> pts = np.array([[0.28, 0.0, 0.01], [0.50, 0.0, 0.01]])
    >>> away_from_edge(pts, "x", -1, (0.32, -0.23), (0.68, 0.23), 0.05)
    1
    >>> away_from_edge(pts, "x", 1, (0.32, -0.23), (0.68, 0.23), 0.05)
    1
    """
    a = _axis(axis)
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    if not len(pts):
        return sign

    def crowded(s: int) -> bool:
        if s > 0:
            return float(pts[:, a].max()) + margin > float(hi[a])
        return float(pts[:, a].min()) - margin < float(lo[a])

    if crowded(sign) and not crowded(-sign):
        return -sign
    return sign


def path_blocked(points: np.ndarray, start: Point, axis: str | int, sign: int,
                 length: float, half_width: float) -> bool:
    """True when some of ``points`` lie in the corridor a push sweeps: from ``start``
    ``length`` along direction ``sign`` of ``axis``, ``half_width`` to either side.

    Used with the clouds of the *other* regions of the belief: a tumble whose sweep
    would drive bricks into a neighbouring region turns around instead.

    >>> pts = np.array([[0.60, 0.0, 0.01]])
    >>> path_blocked(pts, (0.50, 0.0), "x", +1, 0.12, 0.03), path_blocked(pts, (0.50, 0.0), "x", -1, 0.12, 0.03)
    (True, False)
    """
    pts = _xy(points)
    if len(pts) == 0:
        return False
    a = _axis(axis)
    c = np.asarray(start, dtype=float)[:2]
    along = (pts[:, a] - c[a]) * (1.0 if sign >= 0 else -1.0)
    across = np.abs(pts[:, 1 - a] - c[1 - a])
    return bool(np.any((along > 0.0) & (along <= length) & (across <= half_width)))
