# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""FreeCAD integration: a planar face in, a Path.Path of G0/G1/G2/G3 out.

    from pocketing.freecad import path_from_face
    result = path_from_face(face, tool_radius=3, stepover=4.5, server="127.0.0.1:50051")
    obj = FreeCAD.ActiveDocument.addObject("Path::Feature", "Pocket")
    obj.Path = result.path          # result.warnings: the job's warnings

Run inside FreeCAD (freecadcmd or the GUI; Debian: freecad-python3): FreeCAD,
Part and Path are imported by the functions, not by this module. The face must
be planar and horizontal (normal +-Z); its outer wire is the pocket's boundary
and its other wires the islands; lines and circular arcs become exact lines and
arcs, B-splines (and any other curve, through FreeCAD's toBSpline) NURBS.

The job asks for a machining plan (passes in cut order with their links) and
is run by pocketd when `server` is given, else by the embedded `pocket`
command (`pocket_binary`, default `pocket` on PATH). The path: each pass
reached by its link (a retract link: G0 up to `safe_height`, G0 over the
pass's start, G1 down to the face's Z at `plunge_feed`; a stay-down link: G1
at depth), then the pass's lines (G1) and arcs (G2 clockwise, G3
counter-clockwise, I/J relative to the arc's start), closed passes back to
their start; finally G0 to `safe_height`. Entries are plunges in this version:
a helix or ramp entry the plan chose is noted in a comment.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from typing import Any, List, Optional

from google.protobuf import json_format

from .client import Client, PocketingError, build_request
from .convert import _reverse_segment, _bulge_arc
from .types import Level, Pass, Passes, Summary, event_from_pb
from .v1 import pocketing_pb2 as pb


@dataclass
class FaceToolpath:
    """What path_from_face returns."""
    path: Any  # Path.Path
    warnings: List[str]
    levels: List[Level] = field(repr=False)
    passes: List[Pass] = field(repr=False)
    summary: Optional[Summary] = None
    request: Any = field(default=None, repr=False)


# --- face -> pocket ----------------------------------------------------------------

def _xy(v):
    return (float(v.x), float(v.y))


def _edge_segment(edge) -> pb.Segment:
    """The edge in its own parameter direction as one Segment."""
    curve = edge.Curve
    kind = type(curve).__name__
    u0, u1 = edge.FirstParameter, edge.LastParameter
    s = pb.Segment()
    if kind in ("Line", "LineSegment"):
        a, b = edge.valueAt(u0), edge.valueAt(u1)
        s.line.start.x, s.line.start.y = _xy(a)
        s.line.end.x, s.line.end.y = _xy(b)
        return s
    if kind == "Circle":
        c = curve.Center
        a = edge.valueAt(u0)
        s.arc.center.x, s.arc.center.y = _xy(c)
        s.arc.radius = float(curve.Radius)
        s.arc.start_angle = math.atan2(a.y - c.y, a.x - c.x)
        s.arc.sweep_angle = (u1 - u0) * (1.0 if curve.Axis.z > 0 else -1.0)
        return s
    if kind == "BSplineCurve":
        bs = curve.copy()
        if (u0, u1) != (bs.FirstParameter, bs.LastParameter):
            bs.segment(u0, u1)
    else:  # ellipses, Béziers, offset curves, ...: FreeCAD's B-spline of the edge
        bs = curve.toBSpline(u0, u1)
    if bs.isPeriodic():
        bs.setNotPeriodic()
    knots = []
    for k, m in zip(bs.getKnots(), bs.getMultiplicities()):
        knots += [float(k)] * int(m)
    s.nurbs.degree = bs.Degree
    s.nurbs.knots.extend(knots)
    for p in bs.getPoles():
        s.nurbs.control_points.add(x=float(p.x), y=float(p.y))
    if bs.isRational():
        s.nurbs.weights.extend(float(w) for w in bs.getWeights())
    return s


def loop_from_wire(wire, tolerance: float = 1e-6) -> pb.Loop:
    """A Loop from a closed wire: its edges in wire order, each turned to run on
    from where the previous one ended."""
    edges = list(getattr(wire, "OrderedEdges", None) or wire.Edges)
    ends = [(_xy(e.valueAt(e.FirstParameter)), _xy(e.valueAt(e.LastParameter))) for e in edges]
    loop = pb.Loop()
    if len(edges) == 1:
        loop.segments.add().CopyFrom(_edge_segment(edges[0]))
        return loop
    # The first edge runs backwards when its start, not its end, touches the second edge.
    (a0, a1), (b0, b1) = ends[0], ends[1]
    flip_first = min(math.dist(a0, b0), math.dist(a0, b1)) < min(math.dist(a1, b0), math.dist(a1, b1))
    current = None
    for i, e in enumerate(edges):
        s = _edge_segment(e)
        p0, p1 = ends[i]
        if i == 0:
            reverse = flip_first
        else:
            reverse = math.dist(p1, current) < math.dist(p0, current)
        if reverse:
            s = _reverse_segment(s)
            p0, p1 = p1, p0
        if i > 0 and math.dist(p0, current) > max(tolerance, 1e-3):
            raise ValueError(f"wire is not connected: edge {i} starts at {p0}, previous ended at {current}")
        current = p1
        loop.segments.add().CopyFrom(s)
    return loop


def pocket_from_face(face) -> pb.Pocket:
    """A Pocket from a planar horizontal Part.Face: OuterWire the boundary, the other wires islands."""
    u0, u1, v0, v1 = face.ParameterRange
    n = face.normalAt((u0 + u1) / 2, (v0 + v1) / 2)
    if type(face.Surface).__name__ != "Plane" or abs(abs(n.z) - 1) > 1e-9:
        raise ValueError("the face must be planar and horizontal (normal +-Z)")
    pocket = pb.Pocket()
    outer = face.OuterWire
    pocket.boundary.CopyFrom(loop_from_wire(outer))
    for w in face.Wires:
        if not w.isSame(outer):
            pocket.islands.add().CopyFrom(loop_from_wire(w))
    return pocket


# --- passes -> Path ----------------------------------------------------------------

def _arc_command(Path, x0, y0, arc: pb.Arc, z, feed):
    """G2/G3 commands for an arc from (x0, y0), at most 90 degrees each: FreeCAD's
    Python path tools (PathGeom.edgeForCmd) read an arc's direction only for
    half circles and otherwise take the shorter way round."""
    cmds = []
    sweep = arc.sweep_angle
    pieces = max(1, math.ceil(abs(sweep) / (math.pi / 2) - 1e-9))
    cx, cy, r = arc.center.x, arc.center.y, arc.radius
    for k in range(1, pieces + 1):
        a1 = arc.start_angle + sweep * k / pieces
        x1, y1 = cx + r * math.cos(a1), cy + r * math.sin(a1)
        cmds.append(Path.Command("G3" if sweep > 0 else "G2",
                                 {"X": x1, "Y": y1, "Z": z, "I": cx - x0, "J": cy - y0, "F": feed}))
        x0, y0 = x1, y1
    return cmds, (x0, y0)


def _segment_commands(Path, seg: pb.Segment, start, z, feed):
    kind = seg.WhichOneof("curve")
    if kind == "line":
        end = (seg.line.end.x, seg.line.end.y)
        return [Path.Command("G1", {"X": end[0], "Y": end[1], "Z": z, "F": feed})], end
    if kind == "arc":
        return _arc_command(Path, start[0], start[1], seg.arc, z, feed)
    if kind == "polyline":
        cmds, cur = [], start
        pts = [(p.x, p.y) for p in seg.polyline.points]
        bulges = list(seg.polyline.bulges)
        for i in range(len(pts) - 1):
            b = bulges[i] if i < len(bulges) else 0.0
            if b == 0:
                cmds.append(Path.Command("G1", {"X": pts[i + 1][0], "Y": pts[i + 1][1], "Z": z, "F": feed}))
                cur = pts[i + 1]
            else:
                cx, cy, r, a0, sweep = _bulge_arc(pts[i], pts[i + 1], b)
                arc = pb.Arc(center=pb.Point(x=cx, y=cy), radius=r, start_angle=a0, sweep_angle=sweep)
                more, cur = _arc_command(Path, cur[0], cur[1], arc, z, feed)
                cmds += more
        return cmds, cur
    raise ValueError(f"pass segment {kind} is not a line, an arc or a polyline")


def path_from_passes(passes: List[Pass], *, depth: float, safe_height: float, feed: float = 600.0,
                     plunge_feed: float = 200.0):
    """A Path.Path from the passes in cut order (see the module doc)."""
    import Path

    cmds = [Path.Command("(pocketing: %d passes)" % len(passes)), Path.Command("G0", {"Z": safe_height})]
    for p in passes:
        start = p.points[0] if p.points else (p.raw.link.to.x, p.raw.link.to.y)
        if p.link_kind == "LINK_KIND_STAY_DOWN":
            cmds.append(Path.Command("G1", {"X": start[0], "Y": start[1], "Z": depth, "F": feed}))
        else:
            cmds.append(Path.Command("G0", {"Z": safe_height}))
            cmds.append(Path.Command("G0", {"X": start[0], "Y": start[1], "Z": safe_height}))
            if p.entry_kind not in ("ENTRY_KIND_PLUNGE", "ENTRY_KIND_NONE"):
                cmds.append(Path.Command(f"(pass {p.index}: {p.entry_kind} planned, plunged)"))
            cmds.append(Path.Command("G1", {"X": start[0], "Y": start[1], "Z": depth, "F": plunge_feed}))
        cur = start
        if p.segments:
            for s in p.segments:
                more, cur = _segment_commands(Path, s, cur, depth, feed)
                cmds += more
        else:
            for x, y in p.points[1:] + (p.points[:1] if p.closed else []):
                cmds.append(Path.Command("G1", {"X": x, "Y": y, "Z": depth, "F": feed}))
                cur = (x, y)
    cmds.append(Path.Command("G0", {"Z": safe_height}))
    return Path.Path(cmds)


# --- the job -------------------------------------------------------------------------

def _run_embedded(request: pb.GenerateToolpathRequest, pocket_binary: Optional[str], timeout: float):
    binary = pocket_binary or shutil.which("pocket")
    if not binary:
        raise RuntimeError("no pocketd given and no `pocket` on PATH (pass server= or pocket_binary=)")
    with tempfile.TemporaryDirectory(prefix="pocketing-freecad-") as tmp:
        req_path, out_path = os.path.join(tmp, "request.json"), os.path.join(tmp, "events.jsonl")
        with open(req_path, "w") as f:
            f.write(json_format.MessageToJson(request))
        run = subprocess.run([binary, "generate", "--input", req_path, "--output", out_path],
                             capture_output=True, text=True, timeout=timeout)
        if run.returncode not in (0, 3):  # 3: nothing to cut, still a valid result
            raise RuntimeError(f"{binary} generate exited {run.returncode}: {run.stderr.strip()}")
        events = []
        with open(out_path) as f:
            for line in f:
                if line.strip():
                    events.append(event_from_pb(json_format.Parse(line, pb.GenerateToolpathResponse())))
        return events, [l for l in run.stderr.splitlines() if "warning" in l]


def path_from_face(face, tool_radius: float, stepover: float, *, server: Optional[str] = None,
                   pocket_binary: Optional[str] = None, safe_height: Optional[float] = None,
                   feed: float = 600.0, plunge_feed: float = 200.0, timeout: float = 600.0,
                   machining: Optional[dict] = None, **request_fields) -> FaceToolpath:
    """The toolpath of a planar horizontal face (see the module doc). The cut is
    at the face's Z; safe_height defaults to 5 above it. request_fields:
    grid_resolution, scheme, tolerance, label, ... (pocketing.build_request)."""
    pocket = pocket_from_face(face)
    z = float(face.Vertexes[0].Point.z) if face.Vertexes else float(face.BoundBox.ZMin)
    request = build_request(pocket, tool_radius=tool_radius, stepover=stepover,
                            machining=machining if machining is not None else {}, **request_fields)
    warnings: List[str] = []
    if server:
        with Client(server, timeout=timeout) as client:
            events = list(client.generate(request))
    else:
        events, cli_warnings = _run_embedded(request, pocket_binary, timeout)
        warnings += cli_warnings
    levels = [e for e in events if isinstance(e, Level)]
    passes = [p for e in events if isinstance(e, Passes) for p in e.passes]
    summary = next((e for e in events if isinstance(e, Summary)), None)
    if summary is None:
        import grpc

        raise PocketingError(grpc.StatusCode.UNKNOWN, "the stream ended without a summary")
    warnings += [w for w in summary.warnings if w not in warnings]
    path = path_from_passes(passes, depth=z, safe_height=z + 5 if safe_height is None else safe_height,
                            feed=feed, plunge_feed=plunge_feed)
    return FaceToolpath(path, warnings, levels, passes, summary, request)

