"""Contact sets and the support polygon (convex hull of the active contact points).

The support polygon is the convex hull of the contact points projected on the ground plane
(x, y). It can degenerate to a segment (collinear points, e.g. a sole edge) or a point; the
containment, distance and projection below handle all three cases.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from ..checks import is_real
from ..errors import InvalidProblemError
from .kernels import (
    hull_indices_into,
    polygon_planes_batch_into,
    polygon_planes_into,
    project_into,
)
from .vectors import floats, real_array


def convex_hull_indices(points_xy: np.ndarray, tol: float = 1e-12) -> list[int]:
    """Indices of the convex hull vertices, counter-clockwise (Andrew's monotone chain).

    Collinear boundary points are dropped. Returns 1 index for coincident points and 2 for
    collinear ones. Points (n >= 1, 2 or 3) with finite x and y (z ignored); anything else
    is an ``InvalidProblemError``.
    """
    return _hull_indices(_planar_points(points_xy, "convex_hull_indices"), tol,
                         "convex_hull_indices")


def _hull_indices(pts: np.ndarray, tol: float, what: str) -> list[int]:
    """:func:`convex_hull_indices` of checked points (``_planar_points``); an
    ``InvalidProblemError`` naming ``what`` for a NaN or an infinity among their x, y (the
    chain's comparisons gave a wrong hull, [0, 2, 1, 2] for a triangle with a NaN)."""
    if len(pts) >= 2:
        out = np.empty(2 * len(pts), dtype=np.int64)
        count = hull_indices_into(np.ascontiguousarray(pts[:, :2]), float(tol), out)
        if count > 0:
            hull = out[:count].tolist()
            if len(hull) == 2 and np.allclose(pts[hull[0]], pts[hull[1]], atol=1e-12):
                return [hull[0]]
            return hull
        if count < 0:
            raise _nonfinite_points(pts, what)
    elif not (math.isfinite(pts[0, 0]) and math.isfinite(pts[0, 1])):
        raise _nonfinite_points(pts, what)
    return python_hull_indices(pts, tol)  # coincident points: the first


def _nonfinite_points(pts: np.ndarray, what: str, noun: str = "points") -> InvalidProblemError:
    """The error for points (n, >= 2) with a NaN or an infinity among their x, y: ``what``
    and the rows."""
    rows = np.flatnonzero(~np.isfinite(pts[:, :2]).all(axis=1))
    return InvalidProblemError(
        f"{what}: the {noun} must have finite x and y [m], got NaN or inf in row(s) "
        f"{rows[:8].tolist()} ({pts[rows[0], :2].tolist()} first); drop or fix those {noun}")


def _planar_points(points, what: str) -> np.ndarray:
    """``points`` as a float (n >= 1, >= 2) array (x, y first; a float array itself, others
    converted by :func:`~qpforce.solvers.vectors.real_array`); an ``InvalidProblemError``
    naming ``what`` for anything else (an empty or 1-D array gave an ``IndexError``, ragged
    rows numpy's bare ``ValueError``)."""
    pts = points if isinstance(points, np.ndarray) and points.dtype == np.float64 \
        else real_array(points, f"{what}: points", "(n >= 1, 2 or 3)")
    if pts.ndim != 2 or pts.shape[1] < 2 or not len(pts):
        raise InvalidProblemError(f"{what}: points must be an (n >= 1, 2 or 3) array (x, y[, "
                                  f"z]), got shape {pts.shape}")
    return pts


def python_hull_indices(points_xy: np.ndarray, tol: float = 1e-12) -> list[int]:
    """:func:`convex_hull_indices` in plain Python floats (finite points): the compiled
    kernel's reference, and its path for coincident points."""
    pts = np.asarray(points_xy, dtype=float)
    xy = [(x, y) for x, y, *_ in pts.tolist()]
    order = sorted(range(len(xy)), key=xy.__getitem__)

    def cross(o: int, a: int, b: int) -> float:
        (ox, oy), (ax, ay), (bx, by) = xy[o], xy[a], xy[b]
        return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)

    lower: list[int] = []
    for i in order:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], i) <= tol:
            lower.pop()
        lower.append(i)
    upper: list[int] = []
    for i in reversed(order):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], i) <= tol:
            upper.pop()
        upper.append(i)
    hull = lower[:-1] + upper[:-1]
    if not hull:
        return [order[0]]
    if len(hull) == 2 and np.allclose(pts[hull[0]], pts[hull[1]], atol=1e-12):
        return [hull[0]]
    return hull


_NO_PLANES = (np.zeros((0, 2)), np.zeros(0))

_FLOAT64 = np.dtype(np.float64)


def _checked_vertices(vertices_xy) -> np.ndarray:
    """The public constructor's vertices: a new float (k >= 1, 2) array of finite (x, y);
    an ``InvalidProblemError`` saying what to give for anything else."""
    what = "SupportPolygon: the vertices"
    vertices = real_array(vertices_xy, what, "(k >= 1, 2)")
    if vertices.ndim != 2 or vertices.shape[1] != 2:
        hint = "; contact points (x, y, z) take SupportPolygon.from_points(points), which " \
            "ignores z" if vertices.ndim == 2 and vertices.shape[1] == 3 else ""
        raise InvalidProblemError(f"{what} must be a (k >= 1, 2) array of (x, y) [m] "
                                  f"(counter-clockwise), got shape {vertices.shape}{hint}")
    if not len(vertices):
        raise InvalidProblemError(f"{what}: an empty support polygon has no vertices; give at "
                                  f"least one (x, y) [m] (1: a point, 2: a segment)")
    if not np.isfinite(vertices).all():
        raise _nonfinite_points(vertices, "SupportPolygon", "vertices")
    if len(vertices) == 2 and np.allclose(vertices[0], vertices[1], atol=1e-12):
        raise InvalidProblemError(f"{what}: the 2 vertices coincide ({vertices[0].tolist()}), "
                                  f"a segment of no length; give that point alone, or "
                                  f"SupportPolygon.from_points(vertices)")
    return vertices


def _point_xy(point, what: str) -> tuple[float, float]:
    """(x, y) of a point given as 2 numbers, as Python floats (a float (2,) array's at
    once); an ``InvalidProblemError`` naming ``SupportPolygon.what`` for anything else, a
    point (x, y, z) too (the polygon lies in the ground plane: its z was dropped unseen)."""
    if type(point) is np.ndarray and point.shape == (2,) and point.dtype is _FLOAT64:
        x, y = point.tolist()
        return x, y
    p = real_array(point, f"SupportPolygon.{what}: the point", "(2,), its (x, y) [m]")
    if p.shape != (2,):
        given = f" ({p.tolist()})" if p.size <= 6 else ""
        raise InvalidProblemError(
            f"SupportPolygon.{what}: the point must be (x, y) [m], 2 numbers, got shape "
            f"{p.shape}{given}; give x and y only, e.g. point[:2] (the polygon lies in the "
            f"ground plane)")
    x, y = p.tolist()
    return x, y


class SupportPolygon:
    """Convex support polygon with vertices (k, 2) counter-clockwise [m], world x-y.

    The constructor checks its vertices (a copy of them is kept): k >= 1 rows of finite
    (x, y) [m]; from 3 on a strictly convex polygon, counter-clockwise; 2 are a segment, 1 a
    point. An ``InvalidProblemError`` says what is wrong: contact points (n, 3) or in any
    order take :meth:`from_points` (their convex hull), clockwise vertices reversed
    (``vertices[::-1]``). :meth:`unchecked` skips the checks for vertices that are a hull by
    construction (the control loop's polygon cache and the shrunk polygons, every refresh);
    :meth:`from_points` builds that way too, its hull being checked as it is made.
    """

    def __init__(self, vertices_xy: np.ndarray) -> None:
        self._build(_checked_vertices(vertices_xy))
        turns = self._turns()
        if turns and not all(t > 0.0 for t in turns):
            raise self._not_convex(turns)

    @classmethod
    def unchecked(cls, vertices_xy: np.ndarray) -> SupportPolygon:
        """The polygon of ``vertices_xy``, a float (k, 2) array kept as given, without the
        constructor's checks: for vertices that are a convex counter-clockwise hull by
        construction, or are tested after (:meth:`is_convex_ccw`, as the polygon cache does
        when it reuses a contact set's vertex order)."""
        polygon = object.__new__(cls)
        polygon._build(np.asarray(vertices_xy, dtype=float).reshape(-1, 2))
        return polygon

    def _build(self, vertices: np.ndarray) -> None:
        """The vertices (k, 2), their edges and (k >= 3) half-planes."""
        self.vertices = vertices
        k = len(self.vertices)
        if k >= 3:  # edges, inward unit normals and half-plane offsets n . p >= offset
            self._edges, self._normals = np.empty((k, 2)), np.empty((k, 2))
            self._offsets = np.empty(k)
            polygon_planes_into(np.ascontiguousarray(self.vertices), self._edges,
                                self._normals, self._offsets)
            self._halfplanes = [(nx, ny, off) for (nx, ny), off in
                                zip(self._normals.tolist(), self._offsets.tolist(),
                                    strict=True)]
            return
        verts = self.vertices.tolist()  # a segment or a point: its edges only
        edges = [(verts[(i + 1) % k][0] - x, verts[(i + 1) % k][1] - y)
                 for i, (x, y) in enumerate(verts)]
        self._edges = np.array(edges).reshape(-1, 2)
        self._normals, self._offsets = _NO_PLANES

    def _turns(self) -> list[float]:
        """The cross product of each edge with the next (k >= 3; none for a segment or a
        point): all > 0 for a strictly convex counter-clockwise polygon, all < 0 clockwise."""
        if len(self.vertices) < 3:
            return []
        e = self._edges.tolist()
        return [ex * ny - ey * nx for (ex, ey), (nx, ny) in zip(e, e[1:] + e[:1], strict=True)]

    def _not_convex(self, turns: list[float]) -> InvalidProblemError:
        """The constructor's error for vertices that are not strictly convex and
        counter-clockwise (their ``turns``)."""
        if all(t < 0.0 for t in turns):
            return InvalidProblemError(
                f"SupportPolygon: the {len(turns)} vertices run clockwise; give them "
                f"counter-clockwise (vertices[::-1]), or SupportPolygon.from_points(vertices) "
                f"for their convex hull in that order")
        bad = next(i for i, t in enumerate(turns) if not t > 0.0)
        vertex = (bad + 1) % len(turns)
        return InvalidProblemError(
            f"SupportPolygon: the vertices are not a strictly convex counter-clockwise polygon: "
            f"vertex {vertex} {self.vertices[vertex].tolist()} turns the wrong way, repeats "
            f"its neighbour or lies on the line through them; "
            f"SupportPolygon.from_points(vertices) gives their convex hull")

    @property
    def halfplanes(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(inward unit normals (k, 2), offsets (k,)): the polygon is {p : n_i . p >= offset_i};
        None for a segment or a point."""
        return (self._normals, self._offsets) if len(self.vertices) >= 3 else None

    @property
    def projection_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(vertices, edges, inward normals, offsets): the arguments of
        :func:`~qpforce.solvers.kernels.project_into` for this polygon (for kernels that
        project within a larger compiled call)."""
        return self.vertices, self._edges, self._normals, self._offsets

    @classmethod
    def from_points(cls, points: np.ndarray) -> SupportPolygon:
        """The convex hull of contact points (n, 2) or (n, 3) (z ignored)."""
        pts = _planar_points(points, "SupportPolygon.from_points")[:, :2]
        return cls.unchecked(pts[_hull_indices(pts, 1e-12, "SupportPolygon.from_points")])

    @property
    def centroid(self) -> np.ndarray:
        return self.vertices.mean(axis=0)

    def signed_distance(self, point_xy: np.ndarray) -> float:
        """Distance of a point (x, y) [m] to the boundary, negative inside (only for
        non-degenerate polygons); for a segment or a point, the (non-negative) distance to
        it. Anything but 2 numbers (a point (x, y, z) too) is an ``InvalidProblemError``."""
        px, py = _point_xy(point_xy, "signed_distance")
        return self._signed_distance(px, py)

    def _signed_distance(self, px: float, py: float) -> float:
        if len(self.vertices) >= 3:  # >= 0 inside each half-plane
            inside = min(nx * px + ny * py - offset for nx, ny, offset in self._halfplanes)
            if inside >= 0.0:
                return -inside
        # |project(p) - p| in Python floats (as numpy's norm of a 2-vector: sqrt(x x + y y))
        qx, qy = self._project(px, py).tolist()
        dx, dy = qx - px, qy - py
        return math.sqrt(dx * dx + dy * dy)

    def signed_distances(self, points_xy: np.ndarray) -> np.ndarray:
        """:meth:`signed_distance` of many points (n, 2) at once (n,) [m]."""
        p = np.asarray(points_xy, dtype=float)
        if p.size and p.shape[-1:] != (2,):  # (n, 3) was read as (3 n / 2, 2)
            raise InvalidProblemError(
                f"SupportPolygon.signed_distances: the points must be an (n, 2) array of "
                f"(x, y) [m], got shape {p.shape}; give x and y only, e.g. points[:, :2]")
        p = p.reshape(-1, 2)
        out = np.empty(len(p))
        outside = np.ones(len(p), dtype=bool)
        if len(self.vertices) >= 3:
            inside = p @ self._normals.T - self._offsets
            outside = ~np.all(inside >= 0.0, axis=1)
            out[~outside] = -inside[~outside].min(axis=1)
        for i in np.flatnonzero(outside):  # rare in a log: the boundary's nearest point
            out[i] = np.linalg.norm(self.project(p[i]) - p[i])
        return out

    def contains(self, point_xy: np.ndarray, tol: float = 1e-9) -> bool:
        """Whether a point (x, y) [m] lies in the polygon or within ``tol`` of it (a NaN:
        False). Anything but 2 numbers (a point (x, y, z) too) is an
        ``InvalidProblemError``."""
        px, py = _point_xy(point_xy, "contains")
        if tol >= 0.0 and len(self.vertices) >= 3:  # inside every half-plane: distance <= 0
            for nx, ny, offset in self._halfplanes:
                if not nx * px + ny * py - offset >= 0.0:  # outside, or NaN
                    break
            else:
                return True
        return self._signed_distance(px, py) <= tol

    def project(self, point_xy: np.ndarray) -> np.ndarray:
        """Nearest point of the polygon to a point (x, y) [m] (itself if inside), compiled
        (:func:`~qpforce.solvers.kernels.project_into`). Anything but 2 numbers (a point
        (x, y, z) too) is an ``InvalidProblemError``."""
        return self._project(*_point_xy(point_xy, "project"))

    def _project(self, px: float, py: float) -> np.ndarray:
        if not len(self.vertices):
            raise InvalidProblemError("an empty support polygon has no nearest point")
        out = np.empty(2)
        project_into(self.vertices, self._edges, self._normals, self._offsets, px, py, out)
        return out

    def is_convex_ccw(self) -> bool:
        """True when the vertices still form a strictly convex counter-clockwise polygon."""
        return all(t > 0.0 for t in self._turns())

    def shrunk(self, margin_m: float) -> SupportPolygon:
        """The points at least ``margin_m`` [m] inside every edge (a safety margin for the
        desired ZMP): the polygon with every edge moved inward by it. Segments and points are
        returned unchanged. A margin at or beyond the :meth:`inradius` (no point is that far
        inside every edge) leaves the polygon's deepest points, the centre of its largest
        inscribed circle or the segment of centres (a rectangle's, between its long edges):
        the result never grows as the margin grows."""
        if not is_real(margin_m) or math.isnan(margin_m):
            raise InvalidProblemError(f"SupportPolygon.shrunk: the margin must be a length "
                                      f"[m] (<= 0: none), got {margin_m!r}")
        if margin_m <= 0.0 or len(self.vertices) < 3:
            return self
        planes = [(nx, ny, off + margin_m) for nx, ny, off in self._halfplanes]
        vertices = []
        # vertex i lies on edge i-1 and edge i: solve [n_prev; n] x = [off_prev; off]
        for (px, py, p_off), (nx, ny, off) in zip(planes[-1:] + planes[:-1], planes,
                                                  strict=True):
            det = px * ny - py * nx
            if det == 0.0:  # parallel neighbours: no vertex
                vertices.append((math.nan, math.nan))
                continue
            vertices.append(((p_off * ny - py * off) / det, (px * off - p_off * nx) / det))
        shrunk = SupportPolygon.unchecked(np.array(vertices))
        # every vertex inside every moved edge: past the inradius the moved edges cross and
        # their intersections form the polygon turned inside out (convex and counter-clockwise
        # still, inside the original), which grew back as the margin grew
        if all(math.isfinite(x) and math.isfinite(y) for x, y in vertices) \
                and shrunk.is_convex_ccw() and all(
                    nx * x + ny * y - off >= -1e-9 for x, y in vertices
                    for nx, ny, off in planes):
            return shrunk
        return self._eroded(margin_m)

    def _eroded(self, margin_m: float) -> SupportPolygon:
        """:meth:`shrunk` where moving each edge and intersecting neighbours does not give
        it: an edge shorter than the margin allows vanished (the polygon cut by every moved
        edge instead), or nothing is left (the margin at or beyond the inradius: the deepest
        points)."""
        vertices = self.vertices
        for normal, offset in zip(self._normals, self._offsets.tolist(), strict=True):
            vertices = clip_polygon(vertices, normal, offset + margin_m)
        keep = np.any(np.abs(vertices - np.roll(vertices, 1, axis=0)) > 1e-12, axis=1)
        if np.count_nonzero(keep) >= 3:  # else empty, or a sliver within rounding of it
            polygon = SupportPolygon.unchecked(vertices[keep])
            if polygon.is_convex_ccw():
                return polygon
        return SupportPolygon.unchecked(self._deepest()[1])

    def inradius(self) -> float:
        """The radius of the largest circle inside the polygon [m]: the largest margin by
        which :meth:`shrunk` can move every edge inward (half the width of a rectangle);
        0 for a segment or a point."""
        return self._deepest()[0] if len(self.vertices) >= 3 else 0.0

    def _deepest(self) -> tuple[float, np.ndarray]:
        """(the inradius r [m], the deepest points (1 or 2, 2)) for k >= 3. The depth
        min_i (n_i . p - offset_i) is largest where three edges are at one distance (a
        vertex of the linear program max r s.t. n_i . p - r >= offset_i): the points
        equidistant from each three edges, the deepest of them; two at that depth apart are
        the ends of a segment of centres (two parallel edges 2 r apart), else the centre.
        k (k - 1) (k - 2) / 6 candidates: about 1 ms for a contact hull (k <= 16)."""
        usable = np.isfinite(self._normals).all(axis=1)  # a repeated vertex's edge: none
        normals, offsets = self._normals[usable], self._offsets[usable]
        triples = np.array(list(itertools.combinations(range(len(offsets)), 3)),
                           dtype=np.int64).reshape(-1, 3)
        centres, depths = [np.zeros((0, 2))], [np.zeros(0)]
        for start in range(0, len(triples), 4096):  # (4096, k) depths at a time
            chunk = triples[start:start + 4096]
            a = np.empty((len(chunk), 3, 3))
            a[:, :, :2], a[:, :, 2] = normals[chunk], -1.0  # n . p - r = offset
            solvable = np.abs(np.linalg.det(a)) > 1e-12
            x = np.linalg.solve(a[solvable], offsets[chunk][solvable][:, :, None])[:, :2, 0]
            centres.append(x)
            depths.append((x @ normals.T - offsets).min(axis=1))
        centre, depth = np.concatenate(centres), np.concatenate(depths)
        if not len(depth):
            return 0.0, self.centroid[None]
        radius = float(depth.max())
        best = centre[depth >= radius - 1e-12]
        gaps = np.linalg.norm(best[:, None] - best[None], axis=2)
        i, j = np.unravel_index(np.argmax(gaps), gaps.shape)
        ends = best[[i, j]] if gaps[i, j] > 1e-12 else best[:1]
        return max(radius, 0.0), ends


def clip_polygon(vertices: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    """Sutherland-Hodgman: the part of a convex polygon (k, 2) with normal . p >= offset."""
    out: list[np.ndarray] = []
    k = len(vertices)
    for i in range(k):
        a, b = vertices[i], vertices[(i + 1) % k]
        da, db = normal @ a - offset, normal @ b - offset
        if da >= 0:
            out.append(a)
        if (da >= 0) != (db >= 0):
            t = da / (da - db)
            out.append(a + t * (b - a))
    return np.array(out).reshape(-1, 2)


class SupportPolygonCache:
    """Support polygon of a changing contact set, refreshed cheaply in the control loop.

    The hull's vertex indices are kept per contact set; a refresh re-reads the positions in
    that order and recomputes the hull only if the order is no longer convex.
    """

    def __init__(self, margin_m: float, refresh_ticks: int, region=None):
        self.margin_m = float(margin_m)
        self.refresh_ticks = int(refresh_ticks)
        self.region = region  # optional (points, hull) -> admissible polygon (a distributor's)
        self._key: object = None
        self._indices: list[int] = []
        self._age = 0
        self.hull: SupportPolygon | None = None
        self.shrunk: SupportPolygon | None = None

    def get(self, key: object, points: np.ndarray, ticks: int = 1
            ) -> tuple[SupportPolygon, SupportPolygon]:
        """(hull, hull shrunk by the margin [and cut to the admissible region]) of ``points``
        (n, >= 2) for contact set ``key``; the call stands for ``ticks`` consecutive ticks of
        that set (a log replayed a refresh period at a time)."""
        if key != self._key:
            self._indices = convex_hull_indices(points[:, :2])
            self._key = key
            self._age = self.refresh_ticks
        if self._age >= self.refresh_ticks or self.hull is None:
            hull = SupportPolygon.unchecked(points[self._indices, :2])
            if not hull.is_convex_ccw():
                self._indices = convex_hull_indices(points[:, :2])
                hull = SupportPolygon.unchecked(points[self._indices, :2])
            admissible = hull.shrunk(self.margin_m)
            if self.region is not None:
                admissible = self.region(points, admissible)
            self.hull, self.shrunk = hull, admissible
            self._age = 0
        self._age += ticks
        return self.hull, self.shrunk

    def replay_signed_distances(self, key: object, block_points: np.ndarray,
                                queries: np.ndarray) -> np.ndarray:
        """The support polygon's signed distances over a log, in one pass: ``queries`` (m, 2)
        are consecutive ticks of contact set ``key`` in blocks of ``refresh_ticks`` (the
        last may be shorter) and ``block_points`` (B, n, >= 2) the points at each block's
        first tick; returns (m,) what ``get(key, block_points[b], ticks=len(block))[0]
        .signed_distances(block)`` gives block by block, and leaves the cache as those calls
        would. The blocks between two re-hulls share the hull's vertex order, so their
        half-planes are computed in one compiled call and their distances in one stacked
        product (numpy's, as :meth:`SupportPolygon.signed_distances` does per block)."""
        queries = np.asarray(queries, dtype=float).reshape(-1, 2)
        points = np.asarray(block_points, dtype=float)
        size, m = self.refresh_ticks, len(queries)
        n_blocks = -(-m // size) if size > 0 else 0
        if size <= 0 or points.shape[0] != n_blocks:
            raise InvalidProblemError(f"replay_signed_distances: {m} queries in blocks of "
                                      f"{size} need {n_blocks} blocks of points, got "
                                      f"{points.shape[0]}")
        out = np.empty(m)
        if not m:
            return out
        if key != self._key:
            self._indices = convex_hull_indices(points[0, :, :2])
            self._key = key
            self._age = size
        b = 0
        if self._age < size and self.hull is not None:  # the standing polygon serves block 0
            first = queries[:size]
            out[:len(first)] = self.hull.signed_distances(first)
            self._age += len(first)
            b = 1
        last_vertices = None  # of the last block's polygon: the cache's state at the end
        while b < n_blocks:
            indices = self._indices
            if len(indices) < 3:  # a segment or a point: convex by definition
                for block in range(b, n_blocks):
                    polygon = SupportPolygon.unchecked(points[block, indices, :2])
                    rows = slice(block * size, min((block + 1) * size, m))
                    out[rows] = polygon.signed_distances(queries[rows])
                    last_vertices = polygon.vertices
                break
            vertices = np.ascontiguousarray(points[b:, indices, :2])
            count, k = vertices.shape[0], len(indices)
            edges, normals = np.empty((count, k, 2)), np.empty((count, k, 2))
            offsets, convex = np.empty((count, k)), np.empty(count, dtype=np.bool_)
            polygon_planes_batch_into(vertices, edges, normals, offsets, convex)
            bad = np.flatnonzero(~convex)
            good = count if not len(bad) else int(bad[0])  # blocks b .. b + good - 1 as they are
            self._planes_distances(queries, b, good, size, vertices, edges, normals, offsets, out)
            if good:
                last_vertices = vertices[good - 1]
            b += good
            if b < n_blocks:  # not convex any more: the block's own hull
                self._indices = convex_hull_indices(points[b, :, :2])
                polygon = SupportPolygon.unchecked(points[b, self._indices, :2])
                rows = slice(b * size, min((b + 1) * size, m))
                out[rows] = polygon.signed_distances(queries[rows])
                last_vertices = polygon.vertices
                b += 1
        if last_vertices is not None:  # the cache as the last refresh left it
            last_polygon = SupportPolygon.unchecked(last_vertices)
            admissible = last_polygon.shrunk(self.margin_m)
            if self.region is not None:
                admissible = self.region(points[-1], admissible)
            self.hull, self.shrunk = last_polygon, admissible
            self._age = m - (n_blocks - 1) * size
        return out

    @staticmethod
    def _planes_distances(queries: np.ndarray, first_block: int, count: int, size: int,
                          vertices: np.ndarray, edges: np.ndarray, normals: np.ndarray,
                          offsets: np.ndarray, out: np.ndarray) -> None:
        """:meth:`SupportPolygon.signed_distances` of the queries of blocks ``first_block``
        .. + ``count`` - 1 into ``out``, block j's polygon given by row j of the plane arrays:
        n . p - offset for every half-plane (the full blocks stacked), minus the smallest
        where all are >= 0, else the distance to the nearest point of the boundary."""
        if not count:
            return
        m = len(queries)
        start, stop = first_block * size, min((first_block + count) * size, m)
        full = min(count, (stop - start) // size)
        inside = np.empty((stop - start, normals.shape[1]))
        if full:
            rows = queries[start:start + full * size].reshape(full, size, 2)
            inside[:full * size] = (rows @ np.swapaxes(normals[:full], 1, 2)
                                    - offsets[:full, None, :]).reshape(full * size, -1)
        if full < count:  # the log's last block, shorter: its own product, as per block
            inside[full * size:] = queries[start + full * size:stop] @ normals[full].T \
                - offsets[full]
        outside = ~np.all(inside >= 0.0, axis=1)
        result = out[start:stop]
        result[~outside] = -inside[~outside].min(axis=1)
        nearest = np.empty(2)
        for i in np.flatnonzero(outside):  # the boundary's nearest point, as project()
            j = i // size
            p = queries[start + i]
            px, py = floats(p, 2)
            project_into(vertices[j], edges[j], normals[j], offsets[j], px, py, nearest)
            result[i] = np.linalg.norm(nearest - p)
