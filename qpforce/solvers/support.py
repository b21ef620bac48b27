"""Contact sets and the support polygon (convex hull of the active contact points).

The support polygon is the convex hull of the contact points projected on the ground plane
(x, y). It can degenerate to a segment (collinear points, e.g. a sole edge) or a point; the
containment, distance and projection below handle all three cases.
"""

from __future__ import annotations

import numpy as np


def convex_hull_indices(points_xy: np.ndarray, tol: float = 1e-12) -> list[int]:
    """Indices of the convex hull vertices, counter-clockwise (Andrew's monotone chain).

    Collinear boundary points are dropped. Returns 1 index for coincident points and 2 for
    collinear ones.
    """
    pts = np.asarray(points_xy, dtype=float)
    order = sorted(range(len(pts)), key=lambda i: (pts[i, 0], pts[i, 1]))

    def cross(o: int, a: int, b: int) -> float:
        return float((pts[a, 0] - pts[o, 0]) * (pts[b, 1] - pts[o, 1])
                     - (pts[a, 1] - pts[o, 1]) * (pts[b, 0] - pts[o, 0]))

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


class SupportPolygon:
    """Convex support polygon with vertices (k, 2) counter-clockwise [m], world x-y."""

    def __init__(self, vertices_xy: np.ndarray):
        self.vertices = np.asarray(vertices_xy, dtype=float).reshape(-1, 2)
        k = len(self.vertices)
        self._edges = np.roll(self.vertices, -1, axis=0) - self.vertices
        if k >= 3:
            lengths = np.linalg.norm(self._edges, axis=1)
            # inward unit normals of a CCW polygon: rotate the edge by +90 degrees
            self._normals = np.stack([-self._edges[:, 1], self._edges[:, 0]], axis=1)
            self._normals /= lengths[:, None]
            self._offsets = np.einsum("ij,ij->i", self._normals, self.vertices)
            # the same half-planes as float triples: the per-tick inside test in project()
            self._halfplanes = [tuple(row) for row in
                                np.column_stack([self._normals, self._offsets]).tolist()]

    @classmethod
    def from_points(cls, points: np.ndarray) -> SupportPolygon:
        """The convex hull of contact points (n, 2) or (n, 3) (z ignored)."""
        pts = np.asarray(points, dtype=float)[:, :2]
        return cls(pts[convex_hull_indices(pts)])

    @property
    def centroid(self) -> np.ndarray:
        return self.vertices.mean(axis=0)

    def signed_distance(self, point_xy: np.ndarray) -> float:
        """Distance to the boundary, negative inside (only for non-degenerate polygons);
        for a segment or a point, the (non-negative) distance to it."""
        p = np.asarray(point_xy, dtype=float)
        if len(self.vertices) >= 3:
            inside = self._normals @ p - self._offsets  # >= 0 inside each half-plane
            if np.all(inside >= 0.0):
                return -float(inside.min())
        return float(np.linalg.norm(self.project(p) - p))

    def contains(self, point_xy: np.ndarray, tol: float = 1e-9) -> bool:
        return self.signed_distance(point_xy) <= tol

    def project(self, point_xy: np.ndarray) -> np.ndarray:
        """Nearest point of the polygon (itself if inside)."""
        p = np.asarray(point_xy, dtype=float)
        k = len(self.vertices)
        if k == 1:
            return self.vertices[0].copy()
        if k >= 3:
            px, py = p.tolist()
            for nx, ny, offset in self._halfplanes:
                if nx * px + ny * py < offset:
                    break
            else:
                return p.copy()
        best, best_d = p, np.inf
        n_edges = k if k >= 3 else 1
        for i in range(n_edges):
            a, e = self.vertices[i], self._edges[i]
            t = np.clip(np.dot(p - a, e) / np.dot(e, e), 0.0, 1.0)
            c = a + t * e
            d = float(np.dot(p - c, p - c))
            if d < best_d:
                best, best_d = c, d
        return np.array(best)

    def is_convex_ccw(self) -> bool:
        """True when the vertices still form a strictly convex counter-clockwise polygon."""
        if len(self.vertices) < 3:
            return True
        e = self._edges
        nxt = np.roll(e, -1, axis=0)
        return bool(np.all(e[:, 0] * nxt[:, 1] - e[:, 1] * nxt[:, 0] > 0.0))

    def shrunk(self, margin_m: float) -> SupportPolygon:
        """The polygon with every edge moved inward by ``margin_m`` (a safety margin for the
        desired ZMP). Segments and points are returned unchanged; a margin that would empty
        the polygon shrinks it to half its size about the centroid instead."""
        if margin_m <= 0.0 or len(self.vertices) < 3:
            return self
        n, off = self._normals, self._offsets + margin_m
        n_prev, off_prev = np.roll(n, 1, axis=0), np.roll(off, 1)
        # vertex i lies on edge i-1 and edge i: solve [n_prev; n] x = [off_prev; off]
        det = n_prev[:, 0] * n[:, 1] - n_prev[:, 1] * n[:, 0]
        x = (off_prev * n[:, 1] - n_prev[:, 1] * off) / det
        y = (n_prev[:, 0] * off - off_prev * n[:, 0]) / det
        shrunk = SupportPolygon(np.stack([x, y], axis=1))
        if np.all(np.isfinite(shrunk.vertices)) and shrunk.is_convex_ccw() and all(
                self.contains(v) for v in shrunk.vertices):
            return shrunk
        c = self.centroid
        return SupportPolygon(c + 0.5 * (self.vertices - c))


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

    def get(self, key: object, points: np.ndarray) -> tuple[SupportPolygon, SupportPolygon]:
        """(hull, hull shrunk by the margin [and cut to the admissible region]) of ``points``
        (n, >= 2) for contact set ``key``."""
        if key != self._key:
            self._indices = convex_hull_indices(points[:, :2])
            self._key = key
            self._age = self.refresh_ticks
        if self._age >= self.refresh_ticks or self.hull is None:
            hull = SupportPolygon(points[self._indices, :2])
            if not hull.is_convex_ccw():
                self._indices = convex_hull_indices(points[:, :2])
                hull = SupportPolygon(points[self._indices, :2])
            admissible = hull.shrunk(self.margin_m)
            if self.region is not None:
                admissible = self.region(points, admissible)
            self.hull, self.shrunk = hull, admissible
            self._age = 0
        self._age += 1
        return self.hull, self.shrunk
