#!/usr/bin/python3
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""geos_bench: the GEOS peer (shapely's buffer) on the wavy pocket of
bench/wavy_pocket.h (issue 27): 8000 vertices at radius 100 + 2 sin(40 t),
R = 1, S = 2, every level until the first empty one, at the same chord
tolerance as ours and Clipper (--tolerance, default 0.001).

Modes (as clipper_bench's):
  direct    level k is the pocket buffered by -(R + k S);
  repeated  level 0 is the pocket buffered by -R, level k level k-1 by -S.
Round joins; each buffer gets the quad_segs (segments per quarter circle)
whose chords stray at most the tolerance from a circle of that radius.
`seconds` covers the buffering of every level (the polygon in, shapely
geometries out). Errors are |distance(v, boundary) - offset| over every
output vertex. Prints one JSON object:

  {"program":"geos_bench","case":"wavy","mode":"direct","levels":..,
   "contours":..,"vertices":..,"seconds":..,"max_error":..,"geos":"3.11.1"}

Usage: geos_bench.py [--mode direct|repeated] [--tolerance T]
"""

import argparse
import json
import math
import sys
import time

import numpy as np
from shapely.geometry import LinearRing, Point, Polygon
from shapely.geos import geos_version

VERTICES = 8000
R, S = 1.0, 2.0


def wavy():
    t = 2.0 * math.pi * np.arange(VERTICES) / VERTICES
    r = 100.0 + 2.0 * np.sin(40.0 * t)
    return Polygon(np.column_stack((r * np.cos(t), r * np.sin(t))))


def quad_segs(radius, tolerance):
    """Segments per quarter circle whose chords stray <= tolerance."""
    if radius <= tolerance:
        return 1
    step = 2.0 * math.acos(1.0 - tolerance / radius)
    return max(1, math.ceil((math.pi / 2) / step))


def rings(geometry):
    polys = getattr(geometry, "geoms", [geometry])
    for p in polys:
        if p.is_empty:
            continue
        yield p.exterior
        yield from p.interiors


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--mode", choices=["direct", "repeated"], default="direct")
    p.add_argument("--tolerance", type=float, default=1e-3)
    a = p.parse_args()
    if not a.tolerance > 0:
        p.error("--tolerance must be positive")
    pocket = wavy()
    levels = []
    start = time.perf_counter()
    # Bounded: the pocket's inradius is under 100, so at most 51 levels.
    for k in range(1000):
        offset = R + k * S
        if a.mode == "direct" or k == 0:
            level = pocket.buffer(-offset, quad_segs(offset, a.tolerance))
        else:
            level = levels[-1].buffer(-S, quad_segs(S, a.tolerance))
        if level.is_empty:
            break
        levels.append(level)
    seconds = time.perf_counter() - start
    boundary = LinearRing(pocket.exterior.coords)
    contours = vertices = 0
    max_error = 0.0
    for k, level in enumerate(levels):
        offset = R + k * S
        for ring in rings(level):
            contours += 1
            for x, y in ring.coords[:-1]:
                vertices += 1
                max_error = max(max_error, abs(boundary.distance(Point(x, y)) - offset))
    print(json.dumps({"program": "geos_bench", "case": "wavy", "mode": a.mode,
                      "tolerance": a.tolerance, "levels": len(levels), "contours": contours,
                      "vertices": vertices, "seconds": seconds, "max_error": max_error,
                      "geos": ".".join(map(str, geos_version))}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
