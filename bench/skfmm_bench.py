#!/usr/bin/python3
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""skfmm_bench: the peer for grids. scikit-fmm (Debian python3-scikit-fmm)
solves the same problems as speed_bench on the same grids, given the exact
signed distance as its input (its best case: it only has to re-solve a field
it was handed), then scikit-image's find_contours traces the same levels.

One JSON object per line, per order and repeat:
  {"program":"skfmm_bench","case":"fig10","order":2,"h":0.25,"nodes":4020025,
   "distance_seconds":..,"distance_cpu_seconds":..,"contour_seconds":..,
   "total_seconds":..,"levels":5,"contours":11,"vertices":..,"max_error":..,
   "mean_error":..,"bytes_per_node":..}

Cases (as in speed_bench.cc):
  point_source  the box [0, 50]^2 with --side nodes per side; the input is the
                signed distance to the circle of radius 1 about (25, 25), and
                the output plus 1 is compared with the distance to the point
                over every node (the circle's signed distance is r - 1
                everywhere). Levels r = 2, 4, ..., 24.
  fig10         the Fig. 10 pocket on the grid GridFor(bounds, h) makes (2
                cells of margin), levels 11 + 22k below the largest value.
                Errors are over every vertex find_contours returns,
                |phi_exact(v) - level|.
Times are wall clock (time.perf_counter); distance_cpu_seconds is process
CPU time. Memory: bytes_per_node is (VmHWM during the call - VmRSS before)
over the nodes, the input array excluded; VmHWM is reset before each repeat
(/proc/self/clear_refs), so repeats in one process are measured alike.

Usage: skfmm_bench.py --case point_source --side N [--orders 1,2] [--repeats R]
       skfmm_bench.py --case fig10 --h H [--orders 1,2] [--repeats R]
"""

import argparse
import json
import math
import sys
import time

import numpy as np
import skfmm
from skimage import measure


def status_kb(name):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(name + ":"):
                return int(line.split()[1])
    return 0


def reset_peak():
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        pass


def rect_distance(x, y, x0, y0, x1, y1):
    dx = np.maximum(np.maximum(x0 - x, 0.0), x - x1)
    dy = np.maximum(np.maximum(y0 - y, 0.0), y - y1)
    return np.hypot(dx, dy)


def fig10_distance(x, y):
    """Fig10Distance of tests/testing/fixtures.cc, vectorised."""
    inside = np.minimum(np.minimum(x, 500.0 - x), np.minimum(y, 500.0 - y))
    d1 = rect_distance(x, y, 125, 200, 225, 300)
    d2 = rect_distance(x, y, 300, 200, 400, 300)
    d = np.minimum(np.minimum(inside, d1), d2)
    # Inside an island: minus the distance to its boundary.
    for x0, dd in ((125.0, d1), (300.0, d2)):
        inner = -np.minimum(np.minimum(x - x0, x0 + 100.0 - x), np.minimum(y - 200.0, 300.0 - y))
        d = np.where(dd == 0.0, inner, d)
    outside = inside <= 0.0
    d = np.where(outside, -rect_distance(x, y, 0, 0, 500, 500), d)
    return d


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--case", required=True, choices=["point_source", "fig10"])
    p.add_argument("--side", type=int, default=0)
    p.add_argument("--h", type=float, default=0.0)
    p.add_argument("--orders", default="1,2")
    p.add_argument("--repeats", type=int, default=1)
    a = p.parse_args()

    if a.case == "point_source":
        if a.side < 3:
            p.error("--side must be >= 3")
        h = 50.0 / (a.side - 1)
        coords = h * np.arange(a.side)
        x, y = np.meshgrid(coords, coords)  # x varies along a row, as node j*w+i
        r = np.hypot(x - 25.0, y - 25.0)
        r0 = 1.0
        phi = r - r0
        levels = [float(v) for v in range(2, 25, 2)]
        del x, y
    else:
        if not a.h > 0:
            p.error("--h must be positive")
        h = a.h
        w = int(math.ceil(500.0 / h)) + 1 + 4  # GridFor: 2 cells of margin each side
        coords = -2.0 * h + h * np.arange(w)
        x, y = np.meshgrid(coords, coords)
        phi = fig10_distance(x, y)
        del x, y
        levels = []
        k = 0
        while 11.0 + 22.0 * k < phi.max():
            levels.append(11.0 + 22.0 * k)
            k += 1
    nodes = phi.size

    for order in [int(o) for o in a.orders.split(",")]:
        for _ in range(max(1, a.repeats)):
            reset_peak()
            base_kb = status_kb("VmRSS")
            t0 = time.perf_counter()
            c0 = time.process_time()
            d = skfmm.distance(phi, dx=h, order=order)
            distance_cpu = time.process_time() - c0
            t1 = time.perf_counter()
            if a.case == "point_source":
                contour_levels = [lv - r0 for lv in levels]
            else:
                contour_levels = levels
            traced = [measure.find_contours(d, lv) for lv in contour_levels]
            t2 = time.perf_counter()
            peak_kb = status_kb("VmHWM")

            contours = sum(len(t) for t in traced)
            vertices = sum(len(c) for t in traced for c in t)
            if a.case == "point_source":
                err = np.abs(d + r0 - r)
                max_error, mean_error = float(err.max()), float(err.mean())
            else:
                worst, total = 0.0, 0.0
                for lv, t in zip(contour_levels, traced):
                    for c in t:
                        vy = -2.0 * h + h * c[:, 0]
                        vx = -2.0 * h + h * c[:, 1]
                        e = np.abs(fig10_distance(vx, vy) - lv)
                        worst = max(worst, float(e.max()))
                        total += float(e.sum())
                max_error, mean_error = worst, (total / vertices if vertices else 0.0)
            print(json.dumps({
                "program": "skfmm_bench", "case": a.case, "order": order, "h": h,
                "nodes": nodes, "distance_seconds": t1 - t0,
                "distance_cpu_seconds": distance_cpu, "contour_seconds": t2 - t1,
                "total_seconds": t2 - t0, "levels": len(contour_levels),
                "contours": contours, "vertices": vertices, "max_error": max_error,
                "mean_error": mean_error,
                "bytes_per_node": 1024.0 * max(0, peak_kb - base_kb) / nodes,
            }), flush=True)
            del d, traced
    return 0


if __name__ == "__main__":
    sys.exit(main())
