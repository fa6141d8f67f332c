#!/usr/bin/python3
"""engagement_sim: an independent radial-engagement simulator for 2.5D pocket toolpaths.

It shares no code with the planner in core/: it reads the pocket (a GenerateToolpathRequest JSON)
and a tool path (our `pocket generate --output FILE.jsonl` events, a FreeCAD-style G-code program,
or a plain moves JSON), removes material on a raster of its own and measures, at every sample of
every cutting move, the engagement angle.

Definitions
-----------
* Material: the points of the pocket (inside the outer boundary, outside every island) that the
  tool can reach, i.e. that lie within R of a centre whose distance to every wall is >= R.
  Material the tool cannot reach (inside corners narrower than the tool) is reported as
  `unreachable_area`, never as material to cut.
* Engagement at a tool-centre position p moving in direction t: the total angle of the tool's
  leading half circle {p + R u : |u| = 1, u.t >= 0} whose points lie in material not yet removed.
  A straight cut at radial depth ae along a straight wall of material gives arccos(1 - ae/R); a
  full slot gives pi.  Every circle point of a tool whose centre keeps >= R from the walls is
  reachable material or removed material, so for a valid path only the removal history matters.
* Moves: `cut` (a pass, measured), `link` (a stay-down link at depth: it cuts and is measured),
  `entry` (helix, ramp, plunge: it removes material, its engagement is reported separately as
  `entry` and is exempt from the job figures), `rapid` (up at safe height: removes nothing).
  `retracts` counts the stays up (one or more rapid moves) between moves at depth: neither the
  job's first approach nor its final retract.

Model and its error bound
-------------------------
Two fields live on a raster of cell c (default R/40), values at cell centres, read by bilinear
interpolation:

* W: the signed distance to the pocket's walls (> 0 inside), exact at the centres (clamped beyond
  R + 4c, where it is not needed);
* F: min over every swept move segment [a, b] of (distance to [a, b]) - R: removed iff F < 0.  A
  move is stamped into F when it leaves a window of the last `window` (default R/2; evicted in
  chunks of R, so up to window + R) of path length; the segments inside it are tested exactly.

A circle point q is material iff min(W, F)(q) > 0 (the two are kept as one raster, min(W, F))
and it is at distance >= R from every window segment.  The leading half is sampled at N (default 720) angle midpoints (bins of pi/N);
the engagement is (number of material points) * pi / N.  The tool moves are sampled every <= R/20
(`step`) and at every vertex (with the incoming and, where the direction turns, the outgoing
direction); between samples the full capsule is removed, so nothing is skipped.  Arcs are
flattened for removal with a sagitta <= c/20 and measured with their exact tangent.

Error bound.  Where the material boundary is a straight or circular piece (a wall, the straight
edge or round end of a sweep, a cleared disc) the interpolated field places it within
    eps = c^2 / (4 rho)     (rho >= R: the piece's radius of curvature; 0 on straight pieces)
of its true place (the bilinear interpolation error of a distance field of curvature 1/rho);
within c of a corner of the material, where two pieces meet, the field is only 1-Lipschitz and
eps <= sqrt(2) c.  A crossing of the tool circle with the boundary at angle alpha (for a cut at
radial depth ae along a straight wall alpha = theta = arccos(1 - ae/R)) then moves by at most
    d_theta <= min(eps / (R sin(alpha)), sqrt(2 eps / R))
(the second term bounds near-tangent crossings: theta ~ sqrt(2 ae / R) and sqrt is concave), and
the angle quadrature adds at most pi / (2N) per end of each engaged arc.  So the engagement error
at a sample is at most  sum over the engaged arcs' ends of [pi/(2N) + d_theta].  With the
defaults (c = R/40, N = 720, rho >= R): eps <= R/6400, pi/(2N) = 0.125 deg, and a cut whose
crossing is at alpha >= 10 deg is measured within 0.125 + 0.05 = 0.18 deg per end; the worst
tangent case adds sqrt(2/6400) rad = 1.01 deg.  Without the exact window the circles of two
consecutive samples d apart cross at alpha ~ d/R and a pure raster test would misplace up to
asin(eps/d) of the arc; the window keeps every sweep nearer than `window` of path exact.
`bound_deg()` evaluates the bound; tests/engagement checks it against analytic cases.

Residual and unreachable areas count cell centres (area c^2 each): residual = reachable and F >
tol (the request's tolerance), unreachable = inside and not reachable (reach: R - dist(x, C),
C = {W >= R}, from a Euclidean distance transform corrected by W - R at C's nearest cell; its
boundary is within sqrt(2) c). A region's count is off by at most c^2 per cell its boundary
crosses, (sqrt(2) l / c + 2) cells per boundary piece of length l, plus l times the field's
position error: |error| <= sum over pieces of (sqrt(2) l c + 2 c^2 + l eps_field).

Usage (CLI):
  engagement_sim.py --request examples/fig10_two_islands.json --jsonl plan.jsonl [--tool-radius R]
                    [--cell C] [--angles N] [--limit DEG] [--json] [--per-pass]
  engagement_sim.py --request REQ.json --gcode prog.nc --tool-radius R ...
  engagement_sim.py --request REQ.json --moves moves.json ...
"""

import argparse
import json
import math
import re
import sys
import time
from collections import deque

import numpy as np
from scipy import ndimage

# ---------------------------------------------------------------------------------------------
# Geometry input


def _pt(p):
    """_pt returns the (x, y) of a proto3-JSON Point (missing fields are 0)."""
    return (float(p.get("x", 0.0)), float(p.get("y", 0.0)))


def _flatten_arc(center, radius, start, sweep, max_sagitta):
    """_flatten_arc returns the points of an arc (start..end inclusive) with chord sagitta <=
    max_sagitta."""
    if radius <= 0:
        raise ValueError("arc radius must be > 0, got %r" % radius)
    if max_sagitta >= radius:
        n = 8
    else:
        dphi = 2.0 * math.acos(1.0 - max_sagitta / radius)
        n = max(2, int(math.ceil(abs(sweep) / dphi)))
    n = min(n, 200000)
    a = start + sweep * np.arange(n + 1) / n
    return np.column_stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)])


def _segment_points(seg, max_sagitta, where):
    """_segment_points flattens one proto3-JSON Segment; raises ValueError naming `where`."""
    if "line" in seg:
        return np.array([_pt(seg["line"].get("start", {})), _pt(seg["line"].get("end", {}))])
    if "arc" in seg:
        a = seg["arc"]
        return _flatten_arc(_pt(a.get("center", {})), float(a.get("radius", 0.0)),
                            float(a.get("startAngle", 0.0)), float(a.get("sweepAngle", 0.0)),
                            max_sagitta)
    if "cubic" in seg:
        c = seg["cubic"]
        p = [np.array(_pt(c.get(k, {}))) for k in ("p0", "p1", "p2", "p3")]
        n = 256
        t = (np.arange(n + 1) / n)[:, None]
        return ((1 - t) ** 3 * p[0] + 3 * (1 - t) ** 2 * t * p[1] + 3 * (1 - t) * t ** 2 * p[2]
                + t ** 3 * p[3])
    if "polyline" in seg:
        pl = seg["polyline"]
        pts = [_pt(q) for q in pl.get("points", [])]
        bulges = list(pl.get("bulges", []))
        if len(pts) < 2:
            raise ValueError("%s: polyline needs >= 2 points" % where)
        out = [np.array([pts[0]])]
        for i in range(len(pts) - 1):
            b = float(bulges[i]) if i < len(bulges) else 0.0
            p0, p1 = np.array(pts[i]), np.array(pts[i + 1])
            if abs(b) < 1e-12:
                out.append(p1[None, :])
                continue
            sweep = 4.0 * math.atan(b)
            chord = np.linalg.norm(p1 - p0)
            r = chord / (2.0 * abs(math.sin(sweep / 2.0)))
            mid = (p0 + p1) / 2.0
            nrm = np.array([-(p1 - p0)[1], (p1 - p0)[0]]) / chord
            h = r * math.cos(sweep / 2.0) * (1 if b > 0 else -1)
            cen = mid + nrm * h
            st = math.atan2(p0[1] - cen[1], p0[0] - cen[0])
            out.append(_flatten_arc(cen, r, st, sweep, max_sagitta)[1:])
        return np.vstack(out)
    raise ValueError("%s: unsupported segment kind %s (line, arc, cubic, polyline)"
                     % (where, sorted(seg.keys())))


def request_rings(request, max_sagitta):
    """request_rings returns (boundary, islands) of a GenerateToolpathRequest dict as closed
    point arrays (last point dropped when equal to the first)."""
    pocket = request.get("pocket")
    if not pocket or "boundary" not in pocket:
        raise ValueError("request: field 'pocket.boundary' is missing")

    def loop(lp, where):
        segs = lp.get("segments", [])
        if not segs:
            raise ValueError("%s: loop has no segments" % where)
        parts = [_segment_points(s, max_sagitta, "%s.segments[%d]" % (where, i))
                 for i, s in enumerate(segs)]
        pts = np.vstack([parts[0]] + [p[1:] for p in parts[1:]])
        if np.linalg.norm(pts[0] - pts[-1]) < 1e-9:
            pts = pts[:-1]
        if len(pts) < 3:
            raise ValueError("%s: loop has fewer than 3 distinct points" % where)
        return pts

    boundary = loop(pocket["boundary"], "pocket.boundary")
    islands = [loop(isl, "pocket.islands[%d]" % i)
               for i, isl in enumerate(pocket.get("islands", []))]
    return boundary, islands


# ---------------------------------------------------------------------------------------------
# Moves


class Move:
    """Move is one tool-centre move: kind in {cut, link, entry, rapid}, pass_index (-1: none),
    and either a polyline `points` (n x 2) or an arc (center, radius, start angle, sweep)."""

    __slots__ = ("kind", "pass_index", "points", "arc")

    def __init__(self, kind, pass_index, points=None, arc=None):
        if kind not in ("cut", "link", "entry", "rapid"):
            raise ValueError("move kind must be cut, link, entry or rapid, got %r" % kind)
        self.kind = kind
        self.pass_index = pass_index
        self.points = None if points is None else np.asarray(points, dtype=float)
        self.arc = arc

    def end(self):
        """end returns the move's last point."""
        if self.arc is not None:
            (cx, cy), r, a0, sw = self.arc
            return np.array([cx + r * math.cos(a0 + sw), cy + r * math.sin(a0 + sw)])
        return self.points[-1]


def moves_from_passes(passes):
    """moves_from_passes turns MachiningPass dicts (proto3 JSON) into Moves in cut order: the
    link (retract: rapid; stay-down: link), the entry (helix circle, ramp out and back along the
    pass, plunge), then the pass's segments (lines and arcs)."""
    moves = []
    for i, p in enumerate(passes):
        idx = int(p.get("index", i))
        segs = p.get("segments", [])
        if not segs:
            raise ValueError("passes[%d]: no segments" % i)
        start = _seg_start(segs[0], "passes[%d].segments[0]" % i)
        link = p.get("link", {})
        lk = link.get("kind", "LINK_KIND_RETRACT")
        lfrom = np.array(_pt(link.get("from", {}))) if "from" in link else start
        if lk == "LINK_KIND_STAY_DOWN":
            moves.append(Move("link", idx, points=[lfrom, start]))
        elif lk == "LINK_KIND_RETRACT":
            moves.append(Move("rapid", idx, points=[lfrom, start]))
        else:
            raise ValueError("passes[%d].link.kind: unknown %r" % (i, lk))
        entry = p.get("entry", {})
        ek = entry.get("kind", "ENTRY_KIND_NONE")
        if ek == "ENTRY_KIND_HELIX":
            c = _pt(entry.get("center", {}))
            r = float(entry.get("radius", 0.0))
            a0 = math.atan2(start[1] - c[1], start[0] - c[0])
            sw = 2 * math.pi if entry.get("counterClockwise", False) else -2 * math.pi
            if r > 0:
                moves.append(Move("entry", idx, arc=(c, r, a0, sw)))
            else:
                moves.append(Move("entry", idx, points=[start, start]))
        elif ek == "ENTRY_KIND_RAMP":
            length = float(entry.get("rampLength", 0.0))
            if length <= 0:
                length = 0.0
            out = _walk(segs, length, "passes[%d]" % i)
            moves.append(Move("entry", idx, points=np.vstack([out, out[::-1][1:]])))
        elif ek == "ENTRY_KIND_PLUNGE":
            moves.append(Move("entry", idx, points=[start, start]))
        elif ek not in ("ENTRY_KIND_NONE", "ENTRY_KIND_UNSPECIFIED"):
            raise ValueError("passes[%d].entry.kind: unknown %r" % (i, ek))
        for j, s in enumerate(segs):
            where = "passes[%d].segments[%d]" % (i, j)
            if "line" in s:
                moves.append(Move("cut", idx, points=[_pt(s["line"].get("start", {})),
                                                      _pt(s["line"].get("end", {}))]))
            elif "arc" in s:
                a = s["arc"]
                r = float(a.get("radius", 0.0))
                if not r > 0:
                    raise ValueError("%s: arc radius must be > 0" % where)
                moves.append(Move("cut", idx, arc=(_pt(a.get("center", {})), r,
                                                  float(a.get("startAngle", 0.0)),
                                                  float(a.get("sweepAngle", 0.0)))))
            else:
                raise ValueError("%s: a pass segment must be a line or an arc" % where)
    return moves


def _seg_start(seg, where):
    if "line" in seg:
        return np.array(_pt(seg["line"].get("start", {})))
    if "arc" in seg:
        a = seg["arc"]
        c = _pt(a.get("center", {}))
        r = float(a.get("radius", 0.0))
        t = float(a.get("startAngle", 0.0))
        return np.array([c[0] + r * math.cos(t), c[1] + r * math.sin(t)])
    raise ValueError("%s: a pass segment must be a line or an arc" % where)


def _walk(segs, length, where):
    """_walk returns the polyline of the first `length` of a pass (flattened finely)."""
    pts = np.vstack([_segment_points(s, 1e-3, where) for s in segs])
    out = [pts[0]]
    left = length
    for a, b in zip(pts[:-1], pts[1:]):
        d = float(np.linalg.norm(b - a))
        if d >= left:
            out.append(a + (b - a) * (left / d if d > 0 else 0.0))
            break
        out.append(b)
        left -= d
    return np.array(out)


def read_jsonl_passes(path):
    """read_jsonl_passes returns every MachiningPass of a `pocket generate --output` file, in
    order, and the summary events."""
    passes, summaries = [], []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            try:
                e = json.loads(line)
            except json.JSONDecodeError as err:
                raise ValueError("%s:%d: not JSON: %s" % (path, n, err)) from None
            if "passes" in e:
                passes.extend(e["passes"].get("passes", []))
            if "summary" in e:
                summaries.append(e["summary"])
    if not passes:
        raise ValueError("%s: no 'passes' event (was the plan asked for, --plan?)" % path)
    return passes, summaries


_GWORD = re.compile(r"([A-Za-z])\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)")


def moves_from_gcode(text, cut_z=None):
    """moves_from_gcode reads G0/G1/G2/G3 (XY plane, absolute, I J relative to the start) into
    Moves. A move is cutting when its end and start are at the lowest Z of the program (within
    1e-6, or below `cut_z`); G0 at that depth is a stay-down link; a move that changes Z below
    the top while moving in XY (helix, ramp) or a straight plunge is an entry; everything above
    is rapid; arcs at depth about the centre of the entry arc they follow (a helix's clean-up
    turn) are part of the entry. Each descent to depth starts a new pass."""
    cmds = []
    x = y = 0.0
    z = None
    mode = None
    for n, raw in enumerate(text.splitlines(), 1):
        line = re.sub(r"\(.*?\)|;.*", "", raw).strip()
        if not line:
            continue
        words = {}
        gs = []
        for k, v in _GWORD.findall(line):
            k = k.upper()
            if k == "G":
                gs.append(int(float(v)))
            else:
                words[k] = float(v)
        for g in gs:
            if g in (0, 1, 2, 3):
                mode = g
        if mode is None or not any(k in words for k in "XYZ"):
            continue
        nx, ny = words.get("X", x), words.get("Y", y)
        nz = words.get("Z", z)
        cmds.append((mode, (x, y, z), (nx, ny, nz), words.get("I", 0.0), words.get("J", 0.0), n))
        x, y, z = nx, ny, nz
    zs = [c[2][2] for c in cmds if c[2][2] is not None]
    if not zs:
        raise ValueError("G-code: no move with a Z: cannot tell cutting from rapid moves")
    depth = min(zs) + 1e-6 if cut_z is None else cut_z
    moves = []
    pass_index = -1
    for mode, (x0, y0, z0), (x1, y1, z1), i, j, n in cmds:
        z0 = z1 if z0 is None else z0
        down0, down1 = z0 <= depth, z1 <= depth
        xy = (x0, y0) != (x1, y1)
        if down1 and not down0:
            pass_index += 1
        if mode in (2, 3) and xy or mode in (2, 3) and (i or j):
            c = (x0 + i, y0 + j)
            r = math.hypot(x0 - c[0], y0 - c[1])
            if r <= 0:
                raise ValueError("G-code line %d: arc with zero radius" % n)
            a0 = math.atan2(y0 - c[1], x0 - c[0])
            a1 = math.atan2(y1 - c[1], x1 - c[0])
            sw = a1 - a0
            if mode == 2:
                while sw >= 0:
                    sw -= 2 * math.pi
            else:
                while sw <= 0:
                    sw += 2 * math.pi
            geom = dict(arc=(c, r, a0, sw))
        else:
            geom = dict(points=[(x0, y0), (x1, y1)])
        same_helix = ("arc" in geom and moves and moves[-1].kind == "entry"
                      and moves[-1].arc is not None
                      and math.dist(moves[-1].arc[0], geom["arc"][0]) < 1e-3
                      and abs(moves[-1].arc[1] - geom["arc"][1]) < 1e-3)  # 4-decimal words
        if down0 and down1 and same_helix:
            kind = "entry"  # a helix's turn at depth (its clean-up) belongs to the entry
        elif down0 and down1:
            kind = "link" if mode == 0 else "cut"
        elif mode != 0 and z1 < z0:
            # a feed move going down: helix, ramp or plunge
            kind = "entry"
        else:
            kind = "rapid"
        moves.append(Move(kind, max(pass_index, 0), **geom))
    return moves


def moves_from_json(doc):
    """moves_from_json reads {"moves": [{"kind", "pass", "points": [[x, y], ...]}, ...]}."""
    out = []
    for i, m in enumerate(doc.get("moves", [])):
        pts = m.get("points")
        if not pts or len(pts) < 1:
            raise ValueError("moves[%d].points: needs >= 1 point" % i)
        if len(pts) == 1:
            pts = [pts[0], pts[0]]
        out.append(Move(m.get("kind", "cut"), int(m.get("pass", 0)), points=pts))
    if not out:
        raise ValueError("moves: empty")
    return out


# ---------------------------------------------------------------------------------------------
# The simulator


def _seg_dist(px, py, a, b):
    """_seg_dist returns the distance from points (px, py) to the segment [a, b]."""
    ab = b - a
    L2 = float(ab @ ab)
    if L2 <= 0:
        return np.hypot(px - a[0], py - a[1])
    t = ((px - a[0]) * ab[0] + (py - a[1]) * ab[1]) / L2
    t = np.minimum(np.maximum(t, 0.0), 1.0)
    return np.hypot(px - (a[0] + t * ab[0]), py - (a[1] + t * ab[1]))


class Simulator:
    """Simulator removes material along tool-centre moves and measures the engagement.

    pocket: (boundary, islands) closed rings (n x 2 arrays); R: tool radius; cell: raster cell
    (default R/40); angles: leading-half samples N (>= 720 by default); step: path sampling
    (default R/20); window: the exactly-tested recent path length (default R/2); tol: the
    residual tolerance (request's tolerance); raster_only: the plain raster model instead, for
    comparison (every move stamped at once, each circle point read from its cell's centre, no
    interpolation, no exact window)."""

    def __init__(self, boundary, islands, R, cell=None, angles=720, step=None, window=None,
                 tol=1e-3, limit_deg=90.0, raster_only=False):
        if not R > 0:
            raise ValueError("tool radius must be > 0, got %r" % R)
        self.R = float(R)
        self.c = float(cell) if cell else self.R / 40.0
        if not self.c > 0:
            raise ValueError("cell must be > 0, got %r" % cell)
        if angles < 8:
            raise ValueError("angles must be >= 8, got %r" % angles)
        self.N = int(angles)
        self.step = float(step) if step else self.R / 20.0
        if self.step > self.R / 20.0 + 1e-12:
            raise ValueError("step must be <= R/20 = %g, got %g" % (self.R / 20.0, self.step))
        self.window = float(window) if window is not None else self.R / 2.0
        self.tol = float(tol)
        self.limit = math.radians(limit_deg)
        self.raster_only = bool(raster_only)
        rings = [np.asarray(boundary, float)] + [np.asarray(r, float) for r in islands]
        allp = np.vstack(rings)
        pad = 4 * self.c
        c = self.c
        self.x0 = math.floor((allp[:, 0].min() - pad) / c) * c
        self.y0 = math.floor((allp[:, 1].min() - pad) / c) * c
        self.nx = int(math.ceil((allp[:, 0].max() + pad - self.x0) / c)) + 1
        self.ny = int(math.ceil((allp[:, 1].max() + pad - self.y0) / c)) + 1
        if self.nx * self.ny > 60_000_000:
            raise ValueError("raster %d x %d too large: use a coarser --cell" % (self.nx, self.ny))
        self._rings = rings
        self._build_walls(rings)
        # M = min(W, F): > 0 where pocket material is not yet removed
        self.M = self.W.copy()
        beta = -math.pi / 2 + (np.arange(self.N) + 0.5) * math.pi / self.N
        self._cb, self._sb = np.cos(beta), np.sin(beta)
        self._win = deque()  # (a, b, length) of recent segments, oldest first
        self._win_len = 0.0
        self.samples = []  # (kind, pass, weight, engagement)
        self.sample_xy = []  # the tool centre of each sample
        self.retracts = 0
        self._moved = False
        self._up = True
        self._centres = []  # measured tool centres (for the exact gouge check)

    # -- walls ---------------------------------------------------------------------------------
    def centres(self, ix, iy):
        """centres returns the coordinates of cell centres (ix, iy)."""
        return self.x0 + (ix + 0.5) * self.c, self.y0 + (iy + 0.5) * self.c

    def _build_walls(self, rings):
        c, R = self.c, self.R
        cap = R + 4 * c
        xs = self.x0 + (np.arange(self.nx) + 0.5) * c
        ys = self.y0 + (np.arange(self.ny) + 0.5) * c
        D = np.full((self.ny, self.nx), cap)
        cross = np.zeros((self.ny, self.nx + 1), dtype=np.int32)
        for ring in rings:
            for a, b in zip(ring, np.roll(ring, -1, axis=0)):
                lo = np.minimum(a, b) - cap
                hi = np.maximum(a, b) + cap
                i0 = max(0, int((lo[0] - self.x0) / c))
                i1 = min(self.nx, int((hi[0] - self.x0) / c) + 2)
                j0 = max(0, int((lo[1] - self.y0) / c))
                j1 = min(self.ny, int((hi[1] - self.y0) / c) + 2)
                if i0 < i1 and j0 < j1:
                    X, Y = np.meshgrid(xs[i0:i1], ys[j0:j1])
                    D[j0:j1, i0:i1] = np.minimum(D[j0:j1, i0:i1], _seg_dist(X, Y, a, b))
                # even-odd crossings of the horizontal rays to +x through the cell centres
                if a[1] != b[1]:
                    ylo, yhi = min(a[1], b[1]), max(a[1], b[1])
                    jj = np.nonzero((ys >= ylo) & (ys < yhi))[0]
                    if len(jj):
                        xc = a[0] + (ys[jj] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
                        ii = np.clip(np.ceil((xc - self.x0) / c - 0.5).astype(int), 0, self.nx)
                        np.add.at(cross, (jj, ii), 1)
        inside = (np.cumsum(cross, axis=1)[:, : self.nx] % 2) == 1
        self.W = np.where(inside, D, -D)
        # reach: Q = R - dist(x, C), C = {W >= R}; dist corrected by C's cell's offset W(b) - R
        C = self.W >= R
        if not C.any():
            raise ValueError("the tool (R = %g) fits nowhere in the pocket" % R)
        dist, (bj, bi) = ndimage.distance_transform_edt(~C, return_indices=True)
        corr = np.maximum(self.W[bj, bi] - R, 0.0) / c
        Q = R - np.maximum(dist - corr, 0.0) * c
        self.Q = np.where(C, self.W, Q)

    # -- field reads ---------------------------------------------------------------------------
    def _interp(self, G, px, py):
        fx = (px - self.x0) / self.c - 0.5
        fy = (py - self.y0) / self.c - 0.5
        i = np.minimum(np.maximum(np.floor(fx).astype(np.intp), 0), self.nx - 2)
        j = np.minimum(np.maximum(np.floor(fy).astype(np.intp), 0), self.ny - 2)
        tx = np.minimum(np.maximum(fx - i, 0.0), 1.0)
        ty = np.minimum(np.maximum(fy - j, 0.0), 1.0)
        return ((G[j, i] * (1 - tx) + G[j, i + 1] * tx) * (1 - ty)
                + (G[j + 1, i] * (1 - tx) + G[j + 1, i + 1] * tx) * ty)

    def material_at(self, px, py):
        """material_at tells, for points (arrays), whether they are pocket material not yet
        removed (window included)."""
        if self.raster_only:
            i = np.minimum(np.maximum(((px - self.x0) / self.c).astype(np.intp), 0), self.nx - 1)
            j = np.minimum(np.maximum(((py - self.y0) / self.c).astype(np.intp), 0), self.ny - 1)
            return self.M[j, i] > 0
        m = self._interp(self.M, px, py) > 0
        if self._win:
            k = np.nonzero(m)[0]
            if len(k):
                A = np.array([w[0] for w in self._win])
                B = np.array([w[1] for w in self._win])
                AB = B - A
                L2 = np.maximum((AB * AB).sum(axis=1), 1e-300)
                dx = px[k, None] - A[None, :, 0]
                dy = py[k, None] - A[None, :, 1]
                t = np.minimum(np.maximum(
                    (dx * AB[None, :, 0] + dy * AB[None, :, 1]) / L2[None, :], 0.0), 1.0)
                ex = dx - t * AB[None, :, 0]
                ey = dy - t * AB[None, :, 1]
                hit = ((ex * ex + ey * ey) < self.R * self.R).any(axis=1)
                m[k[hit]] = False
        return m

    def engagement(self, p, t):
        """engagement returns the engaged angle (radians) of the leading half at centre p,
        direction t (unit), against the material removed so far."""
        ux = t[0] * self._cb - t[1] * self._sb
        uy = t[0] * self._sb + t[1] * self._cb
        qx = p[0] + self.R * ux
        qy = p[1] + self.R * uy
        return float(np.count_nonzero(self.material_at(qx, qy))) * math.pi / self.N

    # -- removal -------------------------------------------------------------------------------
    def _stamp(self, a, b):
        c, R = self.c, self.R
        m = R + 3 * c
        lo = np.minimum(a, b) - m
        hi = np.maximum(a, b) + m
        i0 = max(0, int((lo[0] - self.x0) / c))
        i1 = min(self.nx, int((hi[0] - self.x0) / c) + 2)
        j0 = max(0, int((lo[1] - self.y0) / c))
        j1 = min(self.ny, int((hi[1] - self.y0) / c) + 2)
        if i0 >= i1 or j0 >= j1:
            return
        xs = self.x0 + (np.arange(i0, i1) + 0.5) * c
        ys = self.y0 + (np.arange(j0, j1) + 0.5) * c
        X, Y = np.meshgrid(xs, ys)
        sub = self.M[j0:j1, i0:i1]
        np.minimum(sub, _seg_dist(X, Y, a, b) - R, out=sub)

    def _push(self, a, b):
        if self.raster_only:
            self._stamp(a, b)
            return
        L = float(np.linalg.norm(b - a))
        if self._win:
            la, lb, ll = self._win[-1]
            d0 = lb - la
            d1 = b - a
            if (ll > 0 and L > 0 and np.array_equal(lb, a) and float(d0 @ d1) > 0
                    and abs(d0[0] * d1[1] - d0[1] * d1[0]) <= 1e-12 * ll * L):
                self._win[-1] = (la, b, ll + L)  # the same straight move: one segment
            else:
                self._win.append((a, b, L))
        else:
            self._win.append((a, b, L))
        self._win_len += L
        if self._win_len <= self.window + self.R:
            return  # evict in chunks of about R: fewer, longer stamps
        while self._win and self._win_len > self.window:
            oa, ob, ol = self._win[0]
            excess = self._win_len - self.window
            if len(self._win) > 1 and ol <= excess:
                self._win.popleft()
                self._win_len -= ol
                self._stamp(oa, ob)
            else:
                cut = oa + (ob - oa) * (min(excess, ol) / ol if ol > 0 else 1.0)
                self._stamp(oa, cut)
                self._win[0] = (cut, ob, ol - min(excess, ol))
                self._win_len -= min(excess, ol)
                break

    def flush(self):
        """flush stamps the window into the raster (before reading areas)."""
        while self._win:
            oa, ob, _ = self._win.popleft()
            self._stamp(oa, ob)
        self._win_len = 0.0

    def clear_disc(self, center, radius):
        """clear_disc marks the disc as removed (a pre-cleared region, for tests)."""
        self.flush()
        c = self.c
        xs = self.x0 + (np.arange(self.nx) + 0.5) * c
        ys = self.y0 + (np.arange(self.ny) + 0.5) * c
        X, Y = np.meshgrid(xs, ys)
        np.minimum(self.M, np.hypot(X - center[0], Y - center[1]) - radius, out=self.M)

    # -- walking -------------------------------------------------------------------------------
    def _sample_move(self, mv):
        """_sample_move returns (points, tangents) of a move: removal points (dense on arcs) and
        a measure mask."""
        if mv.arc is not None:
            (cx, cy), r, a0, sw = mv.arc
            L = abs(sw) * r
            sag = self.c / 20.0
            dphi = 2 * math.acos(max(-1.0, 1 - sag / r)) if sag < r else math.pi / 4
            n = max(1, int(math.ceil(abs(sw) / min(dphi, self.step / r))))
            a = a0 + sw * np.arange(n + 1) / n
            pts = np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])
            sgn = 1.0 if sw > 0 else -1.0
            tan = np.column_stack([-np.sin(a) * sgn, np.cos(a) * sgn])
            return pts, tan, L
        pts = mv.points
        out_p, out_t = [pts[0]], []
        L = 0.0
        for a, b in zip(pts[:-1], pts[1:]):
            d = float(np.linalg.norm(b - a))
            if d <= 1e-12:
                continue
            L += d
            n = max(1, int(math.ceil(d / self.step)))
            tdir = (b - a) / d
            for k in range(1, n + 1):
                out_p.append(a + (b - a) * (k / n))
                out_t.append(tdir)
        if not out_t:
            return np.array([pts[0]]), np.zeros((1, 2)), 0.0
        out_t = [out_t[0]] + out_t
        return np.array(out_p), np.array(out_t), L

    def run(self, moves):
        """run walks the moves in order, measuring and removing."""
        last_t = None
        for mv in moves:
            if mv.kind == "rapid":
                self._up = True
                last_t = None
                continue
            if self._up and self._moved:
                self.retracts += 1  # one per stay up between moves at depth
            self._up = False
            pts, tan, L = self._sample_move(mv)
            if L == 0.0:
                # a plunge: remove the disc, no engagement length
                self._push(pts[0], pts[0])
                self._moved = True
                continue
            self._moved = True
            seglen = np.linalg.norm(np.diff(pts, axis=0), axis=1)
            if mv.arc is not None:
                seglen *= L / seglen.sum()  # weights by arc length, not chord length
            w = np.zeros(len(pts))
            w[1:] += seglen / 2
            w[:-1] += seglen / 2
            for k in range(len(pts)):
                p, t = pts[k], tan[k]
                if k == 0:
                    # the start: measured with the outgoing direction where it turns
                    same = (self.samples and self.samples[-1][0] == mv.kind
                            and self.samples[-1][1] == mv.pass_index)
                    if (last_t is None or not same
                            or float(t @ last_t) < math.cos(math.radians(1.0))):
                        e = self.engagement(p, t)
                        self.samples.append((mv.kind, mv.pass_index, w[0], e))
                        self.sample_xy.append(p)
                    elif self.samples:
                        kk, pi, ww, ee = self.samples[-1]
                        self.samples[-1] = (kk, pi, ww + w[0], ee)
                    continue
                self._centres.append(p)
                e = self.engagement(p, t)
                self.samples.append((mv.kind, mv.pass_index, w[k], e))
                self.sample_xy.append(p)
                self._push(pts[k - 1], p)
            last_t = tan[-1]
        self.flush()

    # -- report --------------------------------------------------------------------------------
    def areas(self):
        """areas returns (residual, unreachable, pocket) areas from the cell centres."""
        cell2 = self.c * self.c
        inside = self.W > 0
        reach = self.Q >= 0
        left = reach & (self.M > self.tol)
        return (float(np.count_nonzero(left)) * cell2,
                float(np.count_nonzero(inside & ~reach)) * cell2,
                float(np.count_nonzero(inside)) * cell2)

    def max_gouge(self):
        """max_gouge returns the largest R - (exact wall distance) over the measured tool
        centres (0: the tool never cuts into a wall by more than the tolerance)."""
        if not self._centres:
            return 0.0
        P = np.array(self._centres)
        d = np.full(len(P), np.inf)
        for ring in self._rings:
            for a, b in zip(ring, np.roll(ring, -1, axis=0)):
                np.minimum(d, _seg_dist(P[:, 0], P[:, 1], a, b), out=d)
        g = float((self.R - d).max())
        return g if g > self.tol else 0.0

    def stats(self, sel):
        """stats returns the length-weighted figures of the samples selected by sel(kind,
        pass)."""
        rows = [(w, e) for k, pi, w, e in self.samples if sel(k, pi)]
        return summarize(rows, self.limit)

    def report(self, per_pass=False):
        """report returns the job's figures as a dict (angles in degrees)."""
        res, unreach, area = self.areas()
        out = {
            "tool_radius": self.R, "cell": self.c, "angles": self.N, "step": self.step,
            "window": self.window, "limit_deg": math.degrees(self.limit),
            "job": self.stats(lambda k, pi: k in ("cut", "link")),
            "passes_only": self.stats(lambda k, pi: k == "cut"),
            "links": self.stats(lambda k, pi: k == "link"),
            "entries": self.stats(lambda k, pi: k == "entry"),
            "residual_area": res, "unreachable_area": unreach, "pocket_area": area,
            "retracts": self.retracts, "max_gouge": self.max_gouge(),
            "error_bound_deg_typical": bound_deg(self.R, self.c, self.N, math.radians(10)),
        }
        if per_pass:
            ids = sorted({pi for k, pi, w, e in self.samples})
            out["per_pass"] = [dict(pass_index=i, **self.stats(
                lambda k, pi, i=i: pi == i and k in ("cut", "link"))) for i in ids]
        return out


def summarize(rows, limit):
    """summarize returns max, p5, p50, p95 (length-weighted, degrees), slotting fraction (>170
    deg), fraction below limit/2 and >= 0.6 limit, and the length of (weight, engagement) rows."""
    if not rows:
        return {"length": 0.0}
    w = np.array([r[0] for r in rows])
    e = np.array([r[1] for r in rows])
    L = float(w.sum())
    order = np.argsort(e, kind="stable")
    es, ws = e[order], w[order]
    cw = np.cumsum(ws)

    def pct(q):
        if L <= 0:
            return float(np.degrees(es[-1]))
        k = int(np.searchsorted(cw, q * L, side="left"))
        return float(np.degrees(es[min(k, len(es) - 1)]))

    frac = (lambda m: float(w[m].sum() / L)) if L > 0 else (lambda m: 0.0)
    return {
        "length": L,
        "max": float(np.degrees(e.max())),
        "p5": pct(0.05), "p50": pct(0.50), "p95": pct(0.95),
        "slot_fraction": frac(e > math.radians(170.0)),
        "below_half_limit": frac(e < limit / 2),
        "at_least_0.6_limit": frac(e >= 0.6 * limit),
        "samples": int(len(e)),
    }


def bound_deg(R, c, N, alpha, rho=None, corner=False):
    """bound_deg returns the stated error bound (degrees) per end of an engaged arc whose
    boundary crossing is at angle alpha (radians), on a boundary of curvature radius rho (None:
    straight; corner: within c of a material corner)."""
    if corner:
        eps = math.sqrt(2) * c
    elif rho is None:
        eps = c * c / (4 * R)  # the sweep's round ends have rho = R; straight pieces are exact
    else:
        eps = c * c / (4 * min(rho, R))
    s = math.sin(alpha)
    d = math.sqrt(2 * eps / R)
    if s > 0:
        d = min(d, eps / (R * s))
    return math.degrees(math.pi / (2 * N) + d)


def simulate(request, moves, R=None, **kw):
    """simulate runs a Simulator on a request dict and moves; returns (simulator, seconds)."""
    R = float(R if R is not None else request.get("toolRadius", 0.0))
    if not R > 0:
        raise ValueError("toolRadius: must be > 0 (give --tool-radius)")
    kw.setdefault("tol", float(request.get("tolerance", 1e-3) or 1e-3))
    cell = kw.get("cell") or R / 40.0
    boundary, islands = request_rings(request, cell / 20.0)
    t0 = time.perf_counter()
    sim = Simulator(boundary, islands, R, **kw)
    sim.run(moves)
    return sim, time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--request", required=True, help="the pocket: GenerateToolpathRequest JSON")
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--jsonl", help="pocket generate --output events (with --plan)")
    src.add_argument("--gcode", help="a G-code program (G0/G1/G2/G3)")
    src.add_argument("--moves", help='{"moves": [{"kind", "pass", "points"}]} JSON')
    ap.add_argument("--tool-radius", type=float, help="tool radius R (default: the request's)")
    ap.add_argument("--cell", type=float, help="raster cell (default R/40)")
    ap.add_argument("--angles", type=int, default=720, help="leading-half samples (720)")
    ap.add_argument("--limit", type=float, default=90.0, help="engagement limit, degrees (90)")
    ap.add_argument("--per-pass", action="store_true", help="figures per pass")
    ap.add_argument("--raster-only", action="store_true",
                    help="the plain raster model (cell-centre test, no exact window), to compare")
    ap.add_argument("--json", action="store_true", help="print JSON")
    a = ap.parse_args(argv)
    try:
        with open(a.request) as f:
            request = json.load(f)
        summaries = []
        if a.jsonl:
            passes, summaries = read_jsonl_passes(a.jsonl)
            moves = moves_from_passes(passes)
        elif a.gcode:
            with open(a.gcode) as f:
                moves = moves_from_gcode(f.read())
        else:
            with open(a.moves) as f:
                moves = moves_from_json(json.load(f))
        sim, secs = simulate(request, moves, R=a.tool_radius, cell=a.cell, angles=a.angles,
                             limit_deg=a.limit, raster_only=a.raster_only)
    except (OSError, ValueError) as err:
        print("engagement_sim: error: %s" % err, file=sys.stderr)
        return 2
    rep = sim.report(per_pass=a.per_pass)
    rep["sim_seconds"] = secs
    if summaries:
        rep["planner_residual_area"] = sum(
            s.get("machining", {}).get("coverage", {}).get("residualArea", 0.0) for s in summaries)
    if a.json:
        print(json.dumps(rep, indent=1))
    else:
        j = rep["job"]
        print("cutting length %.1f, engagement max %.1f p5 %.1f p50 %.1f p95 %.1f deg, slotting "
              "%.1f%%, < limit/2 %.1f%%, >= 0.6 limit %.1f%%; residual %.3f, unreachable %.3f, "
              "retracts %d (%.1f s)" % (
                  j.get("length", 0), j.get("max", 0), j.get("p5", 0), j.get("p50", 0),
                  j.get("p95", 0), 100 * j.get("slot_fraction", 0),
                  100 * j.get("below_half_limit", 0), 100 * j.get("at_least_0.6_limit", 0),
                  rep["residual_area"], rep["unreachable_area"], rep["retracts"], secs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
