# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""Typed views of the streamed events and the server's info.

Every type keeps the protobuf message it was made from in `.raw` (all fields of
pocketing.proto are there, e.g. `Level.raw.contours[0].segments`, the exact
lines and arcs). Points are (x, y) tuples of floats in the request's unit.
numpy and shapely are imported only by the `to_numpy` / `to_shapely` methods.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, List, Optional, Tuple

from .v1 import pocketing_pb2 as pb

Point = Tuple[float, float]


def _points(repeated) -> List[Point]:
    return [(p.x, p.y) for p in repeated]


def _numpy(points: List[Point]):
    import numpy as np

    return np.asarray(points, dtype=float).reshape(-1, 2)


def scheme_name(value: int) -> str:
    return pb.Scheme.Name(value)


@dataclass
class Accepted:
    """JobAccepted: the first event of every stream."""
    job_id: str
    grid_width: int
    grid_height: int
    grid_resolution: float
    grid_origin: Point
    scheme: str
    raw: Any = field(repr=False)

    @classmethod
    def from_pb(cls, m: pb.JobAccepted) -> "Accepted":
        return cls(m.job_id, m.grid_width, m.grid_height, m.grid_resolution,
                   (m.grid_origin.x, m.grid_origin.y), scheme_name(m.scheme), m)


@dataclass
class Contour:
    """One closed toolpath loop: points[-1] != points[0]; material on the left."""
    points: List[Point]
    parent: int
    is_hole: bool
    raw: Any = field(repr=False)

    @classmethod
    def from_pb(cls, m: pb.Contour) -> "Contour":
        return cls(_points(m.points), m.parent, m.is_hole, m)

    @property
    def segments(self):
        """The exact lines and arcs (pocketing.v1.Segment messages; SCHEME_EXACT)."""
        return self.raw.segments

    def to_numpy(self, closed: bool = False):
        """An (N, 2) float array; closed=True repeats the first point at the end."""
        pts = self.points + self.points[:1] if closed else self.points
        return _numpy(pts)

    def to_shapely(self):
        """A shapely LinearRing."""
        from shapely.geometry import LinearRing

        return LinearRing(self.points)


def _signed_area(points: List[Point]) -> float:
    a = 0.0
    for i, (x0, y0) in enumerate(points):
        x1, y1 = points[(i + 1) % len(points)]
        a += x0 * y1 - x1 * y0
    return a / 2


@dataclass
class Level:
    """OffsetLevel: every contour at offset tool_radius + index * stepover."""
    index: int
    offset: float
    contour_offset: float
    contours: List[Contour]
    topology_unresolved: bool
    topology_note: str
    raw: Any = field(repr=False)

    @classmethod
    def from_pb(cls, m: pb.OffsetLevel) -> "Level":
        return cls(m.index, m.offset, m.contour_offset, [Contour.from_pb(c) for c in m.contours],
                   m.topology_unresolved, m.topology_note, m)

    def to_numpy(self, closed: bool = False):
        """One (N, 2) array per contour, in stream order."""
        return [c.to_numpy(closed) for c in self.contours]

    def to_shapely(self):
        """The region inside this level's contours (the tool centre's area at this
        offset) as a shapely MultiPolygon: each outer contour a polygon, each hole
        contour a hole of the outer contour that contains it."""
        from shapely.geometry import MultiPolygon, Polygon

        outers = [c for c in self.contours if not c.is_hole]
        holes = [c for c in self.contours if c.is_hole]
        shells = [Polygon(c.points) for c in outers]
        assigned: List[List[List[Point]]] = [[] for _ in outers]
        for h in holes:
            ring = Polygon(h.points)
            rp = ring.representative_point()
            best = None
            for i, s in enumerate(shells):
                if s.contains(rp) and (best is None or s.area < shells[best].area):
                    best = i
            if best is None:
                raise ValueError(f"level {self.index}: hole contour not inside any outer contour")
            assigned[best].append(h.points)
        return MultiPolygon([Polygon(c.points, assigned[i]) for i, c in enumerate(outers)])


@dataclass
class Pass:
    """MachiningPass: one path of the tool centre at depth, in cut order."""
    index: int
    kind: str
    level: int
    contour: int
    offset: float
    closed: bool
    is_hole: bool
    reversed: bool
    points: List[Point]
    link_kind: str
    link_from: Point
    link_to: Point
    entry_kind: str
    raw: Any = field(repr=False)

    @classmethod
    def from_pb(cls, m: pb.MachiningPass) -> "Pass":
        return cls(m.index, pb.PassKind.Name(m.kind), m.level, m.contour, m.offset, m.closed,
                   m.is_hole, m.reversed, _points(m.points), pb.LinkKind.Name(m.link.kind),
                   (getattr(m.link, "from").x, getattr(m.link, "from").y), (m.link.to.x, m.link.to.y),
                   pb.EntryKind.Name(m.entry.kind), m)

    @property
    def segments(self):
        """The path as pocketing.v1.Segment lines and arcs in cut order."""
        return self.raw.segments

    def to_numpy(self):
        """An (N, 2) array; a closed pass repeats its start at the end."""
        return _numpy(self.points + self.points[:1] if self.closed else self.points)

    def to_shapely(self):
        """A LinearRing for a closed pass, else a LineString."""
        from shapely.geometry import LinearRing, LineString

        return LinearRing(self.points) if self.closed else LineString(self.points)


@dataclass
class Passes:
    """MachiningPasses: the next passes in cut order (machining jobs only)."""
    passes: List[Pass]
    raw: Any = field(repr=False)

    @classmethod
    def from_pb(cls, m: pb.MachiningPasses) -> "Passes":
        return cls([Pass.from_pb(p) for p in m.passes], m)


@dataclass
class Summary:
    """JobSummary: the last event of every successful stream."""
    job_id: str
    label: str
    level_count: int
    warnings: List[str]
    total_seconds: float
    max_distance: float
    grid_choice: str
    certified_levels: int
    machining: Optional[Any]
    raw: Any = field(repr=False)

    @classmethod
    def from_pb(cls, m: pb.JobSummary) -> "Summary":
        return cls(m.job_id, m.label, m.level_count, list(m.warnings), m.total_seconds,
                   m.max_distance, m.grid_choice, m.certified_levels,
                   m.machining if m.HasField("machining") else None, m)


def event_from_pb(m: pb.GenerateToolpathResponse):
    kind = m.WhichOneof("event")
    if kind == "accepted":
        return Accepted.from_pb(m.accepted)
    if kind == "level":
        return Level.from_pb(m.level)
    if kind == "passes":
        return Passes.from_pb(m.passes)
    if kind == "summary":
        return Summary.from_pb(m.summary)
    return None  # an event this client's proto does not know: skipped


@dataclass
class ServerInfo:
    """GetServerInfoResponse."""
    version: str
    schemes: List[str]
    default_scheme: str
    features: List[str]
    workers: int
    queue_capacity: int
    max_grid_nodes: int
    max_request_bytes: int
    max_segments: int
    default_tolerance: float
    draining: bool
    raw: Any = field(repr=False)

    @classmethod
    def from_pb(cls, m: pb.GetServerInfoResponse) -> "ServerInfo":
        return cls(m.version, [scheme_name(s) for s in m.schemes], scheme_name(m.default_scheme),
                   list(m.features), m.workers, m.queue_capacity, m.max_grid_nodes,
                   m.max_request_bytes, m.max_segments, m.default_tolerance, m.draining, m)


@dataclass
class FieldViolation:
    """One google.rpc.BadRequest.FieldViolation: a request field path such as
    `pocket.islands[0].segments[3].arc.radius` and what is wrong with it."""
    field: str
    description: str
