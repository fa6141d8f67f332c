# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""Pockets from shapely polygons and ezdxf entities.

pocket_from_shapely(Polygon) -> pb.Pocket: the exterior is the boundary, each
interior an island, each ring one polyline segment (exact: its vertices).

pockets_from_ezdxf(entities) -> [pb.Pocket]: LINE, ARC, CIRCLE, LWPOLYLINE
(bulges, closed flag) and SPLINE (its B-spline: degree, knots, control points,
weights) become exact segments; open pieces are chained end to end into loops
(within `tolerance`), and the loops are nested even-odd: a loop inside an even
number of others is a pocket's boundary, the loops directly inside it its
islands. Unsupported entities and pieces that close no loop are skipped with a
warning naming the entity (type and handle). This is a small reader for
scripts; `pocket generate --input x.dxf` has the full one (blocks, overlaps,
strays; docs/drawings.md).
"""

from __future__ import annotations

import math
import warnings
from typing import Iterable, List, Optional, Sequence, Tuple

from .v1 import pocketing_pb2 as pb

Point = Tuple[float, float]


# --- shapely -----------------------------------------------------------------------

def _ring_loop(coords) -> pb.Loop:
    pts = [(float(c[0]), float(c[1])) for c in coords]
    if len(pts) < 4:  # shapely rings repeat the first point: a triangle has 4
        raise ValueError("ring with fewer than 3 distinct points")
    if pts[0] != pts[-1]:
        pts.append(pts[0])
    loop = pb.Loop()
    poly = loop.segments.add().polyline
    for x, y in pts:
        poly.points.add(x=x, y=y)
    return loop


def pocket_from_shapely(polygon) -> pb.Pocket:
    """A pb.Pocket from a shapely Polygon: exterior -> boundary, interiors -> islands."""
    if polygon.is_empty:
        raise ValueError("empty polygon")
    if polygon.geom_type != "Polygon":
        raise TypeError(f"expected a shapely Polygon, got {polygon.geom_type}"
                        " (use pockets_from_shapely for a MultiPolygon)")
    if polygon.is_empty:
        raise ValueError("empty polygon")
    pocket = pb.Pocket()
    pocket.boundary.CopyFrom(_ring_loop(polygon.exterior.coords))
    for ring in polygon.interiors:
        pocket.islands.add().CopyFrom(_ring_loop(ring.coords))
    return pocket


def pockets_from_shapely(geometry) -> List[pb.Pocket]:
    """One pb.Pocket per polygon of a Polygon or MultiPolygon."""
    if geometry.geom_type == "Polygon":
        return [pocket_from_shapely(geometry)]
    if geometry.geom_type == "MultiPolygon":
        return [pocket_from_shapely(g) for g in geometry.geoms]
    raise TypeError(f"expected a Polygon or MultiPolygon, got {geometry.geom_type}")


def pocket_to_shapely(pocket: pb.Pocket, chord: float = 0.01):
    """The pocket's area as a shapely Polygon, curves flattened to `chord` sagitta."""
    from shapely.geometry import Polygon

    return Polygon(flatten_loop(pocket.boundary, chord), [flatten_loop(l, chord) for l in pocket.islands])


# --- flattening (containment tests, pocket_to_shapely) -----------------------------

def _arc_points(cx, cy, r, a0, sweep, chord) -> List[Point]:
    n = max(2, int(math.ceil(abs(sweep) / (2 * math.acos(max(-1.0, 1 - chord / r))))) if r > chord else 8)
    return [(cx + r * math.cos(a0 + sweep * i / n), cy + r * math.sin(a0 + sweep * i / n)) for i in range(n + 1)]


def _bspline_points(n: pb.Nurbs, samples: int = 0, chord: float = 0.01) -> List[Point]:
    p, knots, cps = n.degree, list(n.knots), [(c.x, c.y) for c in n.control_points]
    if samples <= 0:  # enough for a sagitta of about `chord` unless sharply curved
        length = sum(math.dist(cps[i], cps[i + 1]) for i in range(len(cps) - 1))
        samples = min(20000, max(64, int(length / math.sqrt(chord))))
    w = list(n.weights) or [1.0] * len(cps)
    lo, hi = knots[p], knots[len(cps)]
    out = []
    for i in range(samples + 1):
        t = lo + (hi - lo) * i / samples
        k = p
        while k < len(cps) - 1 and t >= knots[k + 1]:
            k += 1
        # de Boor on homogeneous coordinates
        d = [(cps[j][0] * w[j], cps[j][1] * w[j], w[j]) for j in range(k - p, k + 1)]
        for r in range(1, p + 1):
            for j in range(p, r - 1, -1):
                i0 = j + k - p
                den = knots[i0 + 1 + p - r] - knots[i0]
                a = 0.0 if den == 0 else (t - knots[i0]) / den
                d[j] = tuple((1 - a) * d[j - 1][c] + a * d[j][c] for c in range(3))
        out.append((d[p][0] / d[p][2], d[p][1] / d[p][2]))
    return out


def segment_points(s: pb.Segment, chord: float = 0.01) -> List[Point]:
    """The segment flattened from its start to its end."""
    kind = s.WhichOneof("curve")
    if kind == "line":
        return [(s.line.start.x, s.line.start.y), (s.line.end.x, s.line.end.y)]
    if kind == "arc":
        a = s.arc
        return _arc_points(a.center.x, a.center.y, a.radius, a.start_angle, a.sweep_angle, chord)
    if kind == "cubic":
        c = s.cubic
        q = [(c.p0.x, c.p0.y), (c.p1.x, c.p1.y), (c.p2.x, c.p2.y), (c.p3.x, c.p3.y)]
        out = []
        for i in range(33):
            t = i / 32
            b = ((1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t * t * (1 - t), t ** 3)
            out.append((sum(b[j] * q[j][0] for j in range(4)), sum(b[j] * q[j][1] for j in range(4))))
        return out
    if kind == "nurbs":
        return _bspline_points(s.nurbs, chord=chord)
    if kind == "polyline":
        pts = [(p.x, p.y) for p in s.polyline.points]
        bulges = list(s.polyline.bulges)
        out = [pts[0]] if pts else []
        for i in range(len(pts) - 1):
            b = bulges[i] if i < len(bulges) else 0.0
            if b == 0:
                out.append(pts[i + 1])
            else:
                cx, cy, r, a0, sweep = _bulge_arc(pts[i], pts[i + 1], b)
                out += _arc_points(cx, cy, r, a0, sweep, chord)[1:]
        return out
    raise ValueError(f"segment without a curve: {s}")


def flatten_loop(loop: pb.Loop, chord: float = 0.01) -> List[Point]:
    out: List[Point] = []
    for s in loop.segments:
        pts = segment_points(s, chord)
        out += pts if not out else pts[1:]
    if len(out) > 1 and math.dist(out[0], out[-1]) < 1e-12:
        out.pop()
    return out


def _bulge_arc(p0: Point, p1: Point, bulge: float):
    """Centre, radius, start angle and sweep of the DXF bulge arc p0 -> p1."""
    sweep = 4 * math.atan(bulge)
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    c = math.hypot(dx, dy)
    h = (c / 2) / math.tan(sweep / 2)  # signed distance of the centre left of p0 -> p1
    cx, cy = (p0[0] + p1[0]) / 2 - dy / c * h, (p0[1] + p1[1]) / 2 + dx / c * h
    r = math.hypot(c / 2, h)
    return cx, cy, r, math.atan2(p0[1] - cy, p0[0] - cx), sweep


# --- ezdxf ----------------------------------------------------------------------------

class _Piece:
    def __init__(self, segments: List[pb.Segment], start: Point, end: Point, name: str, closed: bool):
        self.segments, self.start, self.end, self.name, self.closed = segments, start, end, name, closed


def _name(e) -> str:
    return f"{e.dxftype()} (handle {e.dxf.get('handle', '?')}, layer {e.dxf.get('layer', '0')})"


def _ocs_mirror(e) -> bool:
    """True when the entity's extrusion is (0, 0, -1): its OCS is the WCS mirrored in x."""
    ext = e.dxf.get("extrusion", (0, 0, 1))
    if abs(ext[0]) > 1e-9 or abs(ext[1]) > 1e-9:
        raise ValueError(f"{_name(e)}: not in the XY plane (extrusion {tuple(ext)})")
    return ext[2] < 0


def _seg_line(a: Point, b: Point) -> pb.Segment:
    s = pb.Segment()
    s.line.start.x, s.line.start.y = a
    s.line.end.x, s.line.end.y = b
    return s


def _piece_from_entity(e) -> Optional[_Piece]:
    t = e.dxftype()
    if t == "LINE":
        a, b = (e.dxf.start[0], e.dxf.start[1]), (e.dxf.end[0], e.dxf.end[1])
        return _Piece([_seg_line(a, b)], a, b, _name(e), False)
    if t in ("ARC", "CIRCLE"):
        mirror = _ocs_mirror(e)
        cx, cy, r = e.dxf.center[0], e.dxf.center[1], e.dxf.radius
        if t == "CIRCLE":
            a0, sweep = 0.0, 2 * math.pi
        else:
            a0 = math.radians(e.dxf.start_angle)
            sweep = math.radians((e.dxf.end_angle - e.dxf.start_angle) % 360.0) or 2 * math.pi
        if mirror:  # x -> -x: angles a -> pi - a, counter-clockwise becomes clockwise
            cx, a0, sweep = -cx, math.pi - a0, -sweep
        s = pb.Segment()
        s.arc.center.x, s.arc.center.y, s.arc.radius = cx, cy, r
        s.arc.start_angle, s.arc.sweep_angle = a0, sweep
        start = (cx + r * math.cos(a0), cy + r * math.sin(a0))
        end = (cx + r * math.cos(a0 + sweep), cy + r * math.sin(a0 + sweep))
        return _Piece([s], start, end, _name(e), t == "CIRCLE")
    if t == "LWPOLYLINE":
        mirror = _ocs_mirror(e)
        pts = [(x, y, b) for x, y, b in e.get_points("xyb")]
        if mirror:
            pts = [(-x, y, -b) for x, y, b in pts]
        closed = bool(e.closed)
        if closed and (pts[0][0], pts[0][1]) != (pts[-1][0], pts[-1][1]):
            pts.append((pts[0][0], pts[0][1], 0.0))  # the closing piece keeps the last vertex's bulge
        if len(pts) < 2:
            return None
        s = pb.Segment()
        for x, y, _ in pts:
            s.polyline.points.add(x=x, y=y)
        bulges = [b for _, _, b in pts[:-1]]
        if any(bulges):
            s.polyline.bulges.extend(bulges)
        start, end = (pts[0][0], pts[0][1]), (pts[-1][0], pts[-1][1])
        return _Piece([s], start, end, _name(e), closed)
    if t == "SPLINE":
        tool = e.construction_tool()  # control points, or fitted from fit points
        cps = [(float(p[0]), float(p[1])) for p in tool.control_points]
        s = pb.Segment()
        s.nurbs.degree = tool.degree
        s.nurbs.knots.extend(float(k) for k in tool.knots())
        for x, y in cps:
            s.nurbs.control_points.add(x=x, y=y)
        weights = [float(w) for w in tool.weights()]
        if weights and any(abs(w - 1) > 1e-15 for w in weights):
            s.nurbs.weights.extend(weights)
        ends = _bspline_points(s.nurbs, 1)
        start, end = ends[0], ends[-1]
        return _Piece([s], start, end, _name(e), math.dist(start, end) <= 1e-9)
    return None


def _reverse_segment(s: pb.Segment) -> pb.Segment:
    r = pb.Segment()
    kind = s.WhichOneof("curve")
    if kind == "line":
        return _seg_line((s.line.end.x, s.line.end.y), (s.line.start.x, s.line.start.y))
    if kind == "arc":
        r.arc.CopyFrom(s.arc)
        r.arc.start_angle = s.arc.start_angle + s.arc.sweep_angle
        r.arc.sweep_angle = -s.arc.sweep_angle
    elif kind == "polyline":
        pts = list(s.polyline.points)[::-1]
        n = len(pts)
        bulges = list(s.polyline.bulges) + [0.0] * (n - 1 - len(s.polyline.bulges))
        for p in pts:
            r.polyline.points.add(x=p.x, y=p.y)
        if any(bulges):
            r.polyline.bulges.extend(-b for b in bulges[:n - 1][::-1])
    elif kind == "nurbs":
        n = s.nurbs
        r.nurbs.degree = n.degree
        k0, k1 = n.knots[0], n.knots[-1]
        r.nurbs.knots.extend(k0 + k1 - k for k in reversed(n.knots))
        for p in reversed(n.control_points):
            r.nurbs.control_points.add(x=p.x, y=p.y)
        r.nurbs.weights.extend(reversed(n.weights))
    elif kind == "cubic":
        c = s.cubic
        r.cubic.p0.CopyFrom(c.p3)
        r.cubic.p1.CopyFrom(c.p2)
        r.cubic.p2.CopyFrom(c.p1)
        r.cubic.p3.CopyFrom(c.p0)
    return r


def _chain(pieces: List[_Piece], tolerance: float) -> List[Tuple[pb.Loop, List[str]]]:
    loops: List[Tuple[pb.Loop, List[str]]] = []
    open_pieces = []
    for p in pieces:
        if p.closed or math.dist(p.start, p.end) <= tolerance:
            loop = pb.Loop()
            loop.segments.extend(p.segments)
            loops.append((loop, [p.name]))
        else:
            open_pieces.append(p)
    unused = list(open_pieces)
    while unused:
        first = unused.pop(0)
        segs, names = list(first.segments), [first.name]
        start, end = first.start, first.end
        while math.dist(start, end) > tolerance:
            best = None
            for i, q in enumerate(unused):
                if math.dist(q.start, end) <= tolerance:
                    best = (i, False)
                    break
                if math.dist(q.end, end) <= tolerance:
                    best = (i, True)
                    break
            if best is None:
                break
            q = unused.pop(best[0])
            if best[1]:
                segs += [_reverse_segment(s) for s in reversed(q.segments)]
                end = q.start
            else:
                segs += q.segments
                end = q.end
            names.append(q.name)
        if math.dist(start, end) <= tolerance:
            loop = pb.Loop()
            loop.segments.extend(segs)
            loops.append((loop, names))
        else:
            warnings.warn(f"pocketing: skipped open chain of {', '.join(names)} from {start} to {end}",
                          stacklevel=3)
    return loops


def _area(pts: Sequence[Point]) -> float:
    return abs(sum(pts[i][0] * pts[(i + 1) % len(pts)][1] - pts[(i + 1) % len(pts)][0] * pts[i][1]
                   for i in range(len(pts)))) / 2


def _inside(pt: Point, poly: Sequence[Point]) -> bool:
    x, y = pt
    inside = False
    for i in range(len(poly)):
        (x0, y0), (x1, y1) = poly[i], poly[(i + 1) % len(poly)]
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
    return inside


def pockets_from_ezdxf(entities: Iterable, tolerance: float = 1e-6) -> List[pb.Pocket]:
    """Pockets from ezdxf entities (e.g. doc.modelspace() or a query): see the module doc.
    Raises ValueError when no loop closes."""
    pieces = []
    for e in entities:
        piece = _piece_from_entity(e)
        if piece is None:
            warnings.warn(f"pocketing: skipped unsupported entity {_name(e)}", stacklevel=2)
            continue
        pieces.append(piece)
    loops = _chain(pieces, tolerance)
    if not loops:
        raise ValueError("no closed loop among the entities")
    flat = [flatten_loop(l, 1e-3) for l, _ in loops]
    order = sorted(range(len(loops)), key=lambda i: -_area(flat[i]))
    # parent: the smallest loop containing this one (loops do not cross).
    parent = {}
    for rank, i in enumerate(order):
        probe = flat[i][0]
        for j in reversed(order[:rank]):
            if _inside(probe, flat[j]) or _inside(_midpoint(flat[i]), flat[j]):
                parent[i] = j
                break
    depth = {}
    for i in order:
        depth[i] = 0 if i not in parent else depth[parent[i]] + 1
    pockets = []
    for i in order:
        if depth[i] % 2 == 0:
            p = pb.Pocket()
            p.boundary.CopyFrom(loops[i][0])
            for j in order:
                if parent.get(j) == i:
                    p.islands.add().CopyFrom(loops[j][0])
            pockets.append(p)
    return pockets


def _midpoint(pts: Sequence[Point]) -> Point:
    return pts[len(pts) // 2]
