#!/usr/bin/python3
"""adaptive_bench: our plan and FreeCAD's Adaptive clearing on the same pockets, side by side,
every path measured by the same independent engagement simulation (bench/engagement_sim.py).

Peers, per pocket and engagement limit theta:
  * ours:          `pocket generate --plan` at the stepover S = R (1 - cos theta) (the straight-cut
                   radial depth that gives theta);
  * ours-limited:  the same with `--max-engagement DEG`, when `pocket generate --help` offers it
                   (otherwise the row says it is absent);
  * freecad:       FreeCAD 0.20's area.Adaptive2d (Debian's freecad-python3, headless
                   freecadcmd) with stepOverFactor = S / (2R), tolerance 0.1, the defaults of its
                   Adaptive operation otherwise (helix limit 0, keep-tool-down ratio 3, force
                   inside-out, finishing profile), stock = the pocket's bounding box. Its
                   Cutting paths are cuts, LinkClear moves stay at depth (LiftDistance 0, the
                   operation's default) and are simulated as cutting links, LinkNotClear moves
                   are retracts; each region starts with a helix about HelixCenterPoint through
                   StartPoint (an entry).
Time: ours, the wall time of the `pocket` process (embedded job); FreeCAD, Adaptive2d.Execute's
own time (the freecadcmd start-up is left out). Path length: everything at depth (cuts and
stay-down links; entries and rapids excluded), the engagement figures are over it; cut length:
the passes alone (ours: the passes' segments; FreeCAD: its Cutting paths).

Usage:
  bench/adaptive_bench.py --pocket BUILD/client/pocket [--cases fig10,neck] [--limits 90,60]
                          [--json OUT.json] [--cell C]
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import engagement_sim as E  # noqa: E402

CASES = {
    # name: (request file, R); None: written by many_islands_request
    "fig10": (os.path.join(SOURCE, "examples", "fig10_two_islands.json"), 11.0),
    "neck": (os.path.join(SOURCE, "tests", "engagement", "neck_pocket.json"), 11.0),
    "islands4x4": (None, 3.0),
}


def many_islands_request(n=4):
    """many_islands_request returns the n x n corner block of the many-islands pocket
    (tests/testing/fixtures.h: islands at (25 + 50i, 25 + 50j), regular 64-gons of circumradius
    9, vertex k at angle 2 pi k / 64) in the square [0, 50 n]^2, R = 3, S = 4."""
    side = 50.0 * n

    def line(a, b):
        return {"line": {"start": {"x": a[0], "y": a[1]}, "end": {"x": b[0], "y": b[1]}}}

    corners = [(0, 0), (side, 0), (side, side), (0, side)]
    islands = []
    for j in range(n):
        for i in range(n):
            c = (25.0 + 50.0 * i, 25.0 + 50.0 * j)
            v = [(c[0] + 9.0 * math.cos(2 * math.pi * k / 64),
                  c[1] + 9.0 * math.sin(2 * math.pi * k / 64)) for k in range(65)]
            v[64] = v[0]
            islands.append({"segments": [line(v[k], v[k + 1]) for k in range(64)]})
    return {"label": "many-islands-%dx%d" % (n, n), "toolRadius": 3, "stepover": 4,
            "scheme": "SCHEME_EXACT", "tolerance": 0.001,
            "pocket": {"boundary": {"segments": [line(corners[k], corners[(k + 1) % 4])
                                                 for k in range(4)]},
                       "islands": islands}}

FREECAD_SCRIPT = r'''
import json, os, time
import area
with open(os.environ["ADAPTIVE_IN"]) as f:
    job = json.load(f)
a2d = area.Adaptive2d()
a2d.stepOverFactor = job["stepOverFactor"]
a2d.toolDiameter = job["toolDiameter"]
a2d.helixRampDiameter = job["helixRampDiameter"]
a2d.keepToolDownDistRatio = job["keepToolDownDistRatio"]
a2d.stockToLeave = 0.0
a2d.tolerance = job["tolerance"]
a2d.forceInsideOut = True
a2d.finishingProfile = True
a2d.opType = area.AdaptiveOperationType.ClearingInside
paths = [[tuple(p) for p in ring] for ring in job["paths"]]
stock = [[tuple(p) for p in ring] for ring in job["stock"]]
t0 = time.perf_counter()
res = a2d.Execute(stock, paths, lambda tp: False)
secs = time.perf_counter() - t0
out = {"seconds": secs, "regions": []}
for r in res:
    out["regions"].append({
        "helix": list(r.HelixCenterPoint), "start": list(r.StartPoint),
        "paths": [[int(m), [list(p) for p in pts]] for m, pts in r.AdaptivePaths],
        "return": int(r.ReturnMotionType)})
with open(os.environ["ADAPTIVE_OUT"], "w") as f:
    json.dump(out, f)
'''


def freecad_moves(out):
    """freecad_moves turns Adaptive2d regions into engagement_sim Moves (see the module doc)."""
    moves = []
    pass_index = 0
    last = None
    for r in out["regions"]:
        hc, st = r["helix"], r["start"]
        if last is not None:
            moves.append(E.Move("rapid", pass_index, points=[last, st]))
        rad = math.hypot(st[0] - hc[0], st[1] - hc[1])
        if rad > 1e-9:
            a0 = math.atan2(st[1] - hc[1], st[0] - hc[0])
            moves.append(E.Move("entry", pass_index, arc=(tuple(hc), rad, a0, -2 * math.pi)))
        else:
            moves.append(E.Move("entry", pass_index, points=[st, st]))
        last = st
        for mtype, pts in r["paths"]:
            if not pts:
                continue
            chain = [last] + pts if last is not None else pts
            if mtype == 0:  # Cutting
                pass_index += 1
                moves.append(E.Move("cut", pass_index, points=chain))
            elif mtype in (1, 3):  # LinkClear (at depth + LiftDistance 0), LinkClearAtPrevPass
                moves.append(E.Move("link", pass_index, points=chain))
            elif mtype == 2:  # LinkNotClear: up to the clearance height
                moves.append(E.Move("rapid", pass_index, points=chain))
            else:
                raise ValueError("Adaptive2d: unknown motion type %d" % mtype)
            last = pts[-1]
    return moves


def ring_orient(ring, ccw):
    """ring_orient returns the ring as a list, counter-clockwise when ccw."""
    pts = [list(map(float, p)) for p in ring]
    area2 = sum(pts[i][0] * pts[i - 1][1] - pts[i - 1][0] * pts[i][1] for i in range(len(pts)))
    is_ccw = area2 < 0
    return pts if is_ccw == ccw else pts[::-1]


def run_freecad(request, R, S, tolerance, workdir):
    """run_freecad runs Adaptive2d in freecadcmd; returns (output dict, wall seconds)."""
    exe = shutil.which("freecadcmd")
    if not exe:
        raise RuntimeError("freecadcmd not found (Debian package freecad-python3)")
    boundary, islands = E.request_rings(request, 0.01)
    xs = [p[0] for p in boundary]
    ys = [p[1] for p in boundary]
    job = {
        "stepOverFactor": S / (2 * R), "toolDiameter": 2 * R, "helixRampDiameter": 0.0,
        "keepToolDownDistRatio": 3.0, "tolerance": tolerance,
        "paths": [ring_orient(boundary, True)] + [ring_orient(i, False) for i in islands],
        "stock": [[[min(xs), min(ys)], [max(xs), min(ys)], [max(xs), max(ys)],
                   [min(xs), max(ys)]]],
    }
    jin = os.path.join(workdir, "adaptive_in.json")
    jout = os.path.join(workdir, "adaptive_out.json")
    script = os.path.join(workdir, "adaptive_run.py")
    with open(jin, "w") as f:
        json.dump(job, f)
    with open(script, "w") as f:
        f.write(FREECAD_SCRIPT)
    env = dict(os.environ, ADAPTIVE_IN=jin, ADAPTIVE_OUT=jout)
    t0 = time.perf_counter()
    p = subprocess.run([exe, script], env=env, capture_output=True, text=True, timeout=1800,
                       cwd=workdir)
    wall = time.perf_counter() - t0
    if p.returncode != 0 or not os.path.exists(jout):
        raise RuntimeError("freecadcmd failed (exit %d): %s" % (p.returncode, p.stderr[-2000:]))
    with open(jout) as f:
        return json.load(f), wall


def run_ours(pocket, request_path, R, S, workdir, max_engagement=None):
    """run_ours runs `pocket generate --plan`; returns (passes, summaries, wall seconds)."""
    out = os.path.join(workdir, "ours.jsonl")
    cmd = [pocket, "generate", "--input", request_path, "--tool-radius", repr(R),
           "--stepover", repr(S), "--plan", "--output", out]
    if max_engagement is not None:
        cmd += ["--max-engagement", repr(max_engagement)]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError("%s: exit %d: %s" % (" ".join(cmd), p.returncode, p.stderr[-2000:]))
    passes, summaries = E.read_jsonl_passes(out)
    return passes, summaries, wall


def save(directory, name, doc):
    """save writes doc as JSON to directory/name when directory is given."""
    if directory:
        os.makedirs(directory, exist_ok=True)
        with open(os.path.join(directory, name), "w") as f:
            json.dump(doc, f)


def has_flag(pocket, flag):
    """has_flag tells whether `pocket generate --help` lists flag."""
    p = subprocess.run([pocket, "generate", "--help"], capture_output=True, text=True, timeout=60)
    return flag in (p.stdout + p.stderr)


def measure(request, moves, R, cell, limit):
    sim, secs = E.simulate(request, moves, R=R, cell=cell, limit_deg=limit)
    rep = sim.report()
    j = rep["job"]
    c = rep["passes_only"]
    return {
        "path_length": j.get("length", 0.0), "cut_length": c.get("length", 0.0),
        "link_length": rep["links"].get("length", 0.0), "link_max": rep["links"].get("max"),
        "cuts_only": {k: c.get(k) for k in ("max", "p5", "p50", "p95", "slot_fraction")},
        "max": j.get("max"), "p5": j.get("p5"),
        "p50": j.get("p50"), "p95": j.get("p95"), "slot_fraction": j.get("slot_fraction"),
        "below_half_limit": j.get("below_half_limit"),
        "at_least_0.6_limit": j.get("at_least_0.6_limit"),
        "entry_max": rep["entries"].get("max"), "residual_area": rep["residual_area"],
        "unreachable_area": rep["unreachable_area"], "retracts": rep["retracts"],
        "max_gouge": rep["max_gouge"], "sim_seconds": secs,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description="ours vs FreeCAD Adaptive, same simulation")
    ap.add_argument("--pocket", required=True, help="the built pocket CLI")
    ap.add_argument("--cases", default="fig10,neck,islands4x4",
                    help="comma list of %s" % ",".join(CASES))
    ap.add_argument("--limits", default="90,60", help="engagement limits, degrees")
    ap.add_argument("--tolerance", type=float, default=0.1, help="FreeCAD tolerance (0.1)")
    ap.add_argument("--cell", type=float, help="simulation cell (default R/40)")
    ap.add_argument("--no-freecad", action="store_true", help="skip the FreeCAD peer")
    ap.add_argument("--json", help="write the rows here")
    ap.add_argument("--save-dir", help="keep every peer's raw path here (JSON lines, Adaptive2d "
                    "output as JSON)")
    a = ap.parse_args(argv)
    if not os.access(a.pocket, os.X_OK):
        print("adaptive_bench: error: --pocket %s is not an executable" % a.pocket,
              file=sys.stderr)
        return 2
    limited = has_flag(a.pocket, "--max-engagement")
    if not limited:
        print("adaptive_bench: `pocket generate --help` has no --max-engagement: the "
              "ours-limited column is skipped", file=sys.stderr)
    rows = []
    with tempfile.TemporaryDirectory(prefix="adaptive_bench.") as work:
        for case in a.cases.split(","):
            if case not in CASES:
                print("adaptive_bench: error: --cases: unknown %r (%s)" % (case, ",".join(CASES)),
                      file=sys.stderr)
                return 2
            path, R = CASES[case]
            if path is None:
                request = many_islands_request()
                path = os.path.join(work, case + ".json")
                with open(path, "w") as f:
                    json.dump(request, f)
            else:
                with open(path) as f:
                    request = json.load(f)
            for limit in [float(x) for x in a.limits.split(",")]:
                S = round(R * (1 - math.cos(math.radians(limit))), 9)
                base = {"case": case, "limit_deg": limit, "R": R, "S": S}
                passes, summ, wall = run_ours(a.pocket, path, R, S, work)
                save(a.save_dir, "%s_%g_ours.json" % (case, limit), passes)
                row = dict(base, peer="ours", seconds=wall,
                           plan_seconds=sum(s.get("totalSeconds", 0.0) for s in summ))
                row.update(measure(request, E.moves_from_passes(passes), R, a.cell, limit))
                rows.append(row)
                print(json.dumps(row), file=sys.stderr)
                if limited:
                    passes, summ, wall = run_ours(a.pocket, path, R, S, work, max_engagement=limit)
                    row = dict(base, peer="ours-limited", seconds=wall,
                               plan_seconds=sum(s.get("totalSeconds", 0.0) for s in summ))
                    row.update(measure(request, E.moves_from_passes(passes), R, a.cell, limit))
                else:
                    row = dict(base, peer="ours-limited", skipped="no --max-engagement flag")
                rows.append(row)
                if not a.no_freecad:
                    try:
                        out, wall = run_freecad(request, R, S, a.tolerance, work)
                        save(a.save_dir, "%s_%g_freecad.json" % (case, limit), out)
                        row = dict(base, peer="freecad", seconds=out["seconds"],
                                   process_seconds=wall, tolerance=a.tolerance,
                                   step_over_factor=S / (2 * R))
                        row.update(measure(request, freecad_moves(out), R, a.cell, limit))
                    except (RuntimeError, subprocess.TimeoutExpired) as err:
                        row = dict(base, peer="freecad", skipped=str(err))
                    rows.append(row)
                    print(json.dumps(row), file=sys.stderr)
    hdr = ("case", "limit", "peer", "time s", "max", "p5", "p50", "p95", "slot %", "<lim/2 %",
           ">=.6lim %", "path (cut + link)", "residual", "retracts")
    print("| " + " | ".join(hdr) + " |")
    print("|" + "---|" * len(hdr))
    for r in rows:
        if "skipped" in r:
            print("| %s | %g | %s | skipped: %s |" % (r["case"], r["limit_deg"], r["peer"],
                                                    r["skipped"][:80]))
            continue
        print("| %s | %g | %s | %.2f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | "
              "%.0f + %.0f | %.2f | %d |" % (
                  r["case"], r["limit_deg"], r["peer"], r["seconds"], r["max"], r["p5"],
                  r["p50"], r["p95"], 100 * r["slot_fraction"], 100 * r["below_half_limit"],
                  100 * r["at_least_0.6_limit"], r["cut_length"], r["link_length"],
                  r["residual_area"], r["retracts"]))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
