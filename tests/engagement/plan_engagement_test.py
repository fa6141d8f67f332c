#!/usr/bin/python3
"""plan_engagement_test: the built `pocket generate --plan` measured by the independent
simulation (bench/engagement_sim.py).

  --mode plan:   Fig. 10 (R = 11, S = 11) and the neck pocket with the plain plan: the tool never
                 cuts into a wall, the simulation's residual agrees with the planner's (0), the
                 plan read from its G-code program gives the same figures as from its passes,
                 the planner's own engagement report (--report-engagement) agrees with the
                 simulation within the bounds, and the figures are printed (max / p95 / median
                 / slotting).
  --mode limit:  with `--max-engagement DEG` (60 and 90) on Fig. 10 and the neck pocket: every
                 sample outside the entries is within the limit + 2 degrees (issue 23's target),
                 no slotting, residual 0, no gouge. Exits 77 (skipped) when `pocket generate
                 --help` has no --max-engagement.

Run: plan_engagement_test.py --pocket BUILD/client/pocket --source-dir SRC --mode plan|limit
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

SKIP = 77


def run(pocket, request, R, S, out, extra=()):
    cmd = [pocket, "generate", "--input", request, "--tool-radius", repr(R), "--stepover",
           repr(S), "--plan", "--output", out] + list(extra)
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    if p.returncode != 0:
        raise AssertionError("%s: exit %d\n%s" % (" ".join(cmd), p.returncode, p.stderr))


def check(E, request_path, jsonl, R, cell, limit=None):
    """check simulates one plan; returns its report after the assertions common to both modes."""
    with open(request_path) as f:
        request = json.load(f)
    passes, summaries = E.read_jsonl_passes(jsonl)
    sim, secs = E.simulate(request, E.moves_from_passes(passes), R=R, cell=cell,
                           limit_deg=limit or 90.0)
    rep = sim.report()
    planner_residual = sum(s.get("machining", {}).get("coverage", {}).get("residualArea", 0.0)
                           for s in summaries)
    j = rep["job"]
    print("%s R %g%s: cutting length %.1f, max %.2f p95 %.2f p50 %.2f p5 %.2f deg, slotting "
          "%.2f%%, >= 0.6 limit %.1f%%, residual %.3f (planner %.3f), retracts %d, sim %.1f s"
          % (os.path.basename(request_path), R, " limit %g" % limit if limit else "", j["length"],
             j["max"], j["p95"], j["p50"], j["p5"], 100 * j["slot_fraction"],
             100 * j["at_least_0.6_limit"], rep["residual_area"], planner_residual,
             rep["retracts"], secs))
    failures = []
    if rep["max_gouge"] > 0:
        failures.append("the tool cuts %.6g into a wall" % rep["max_gouge"])
    # the planner's coverage is exact where the tool fits: the simulation's residual is then
    # at most a few of its cells (13 cells of (R/40)^2 at R = 11 make 1 unit^2)
    if planner_residual == 0 and rep["residual_area"] > 1.0:
        failures.append("residual %.3f > 1 where the planner reports 0" % rep["residual_area"])
    if not 0 <= j["p5"] <= j["p50"] <= j["p95"] <= j["max"] <= 180:
        failures.append("percentiles out of order: %r" % j)
    return rep, failures


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pocket", required=True)
    ap.add_argument("--source-dir", required=True)
    ap.add_argument("--mode", choices=("plan", "limit"), required=True)
    a = ap.parse_args()
    sys.path.insert(0, os.path.join(a.source_dir, "bench"))
    import engagement_sim as E

    cases = [(os.path.join(a.source_dir, "examples", "fig10_two_islands.json"), 11.0),
             (os.path.join(a.source_dir, "tests", "engagement", "neck_pocket.json"), 11.0)]
    failures = []
    with tempfile.TemporaryDirectory(prefix="plan_engagement.") as work:
        out = os.path.join(work, "plan.jsonl")
        if a.mode == "plan":
            for request, R in cases:
                nc = os.path.join(work, "plan.nc")
                run(a.pocket, request, R, R, out, ["--gcode", nc, "--report-engagement"])
                rep, f = check(E, request, out, R, None)
                # the planner's own report (its material model, cell R/40) against this
                # independent simulation of the same passes: the median and the 95th
                # percentile within the two models' bounds plus a degree of sampling
                _, summaries = E.read_jsonl_passes(out)
                ours = summaries[-1]["machining"]["engagement"]
                deg = 180.0 / math.pi
                eps = ours["resolution"] * (math.sqrt(0.5) + 0.125) / R

                def model_bound(theta):
                    # the planner model's bound at engagement theta (material_model.h)
                    a = abs(math.cos(theta)) + eps
                    c = eps / math.sqrt(1 - a * a) if a < 1 else math.pi * math.sqrt(eps)
                    return min(c, math.pi * math.sqrt(eps)) + math.pi / 360

                for k in ("p50", "p95", "max"):
                    mine, theirs = ours["job"].get(k, 0.0) * deg, rep["job"][k]
                    bound = model_bound(mine / deg) * deg + 1.0
                    print("  %s: planner %.2f, simulation %.2f (bound %.2f)" % (k, mine, theirs,
                                                                              bound))
                    if abs(mine - theirs) > bound:
                        f.append("planner's %s %.2f deg, the simulation's %.2f (bound %.2f)" %
                                 (k, mine, theirs, bound))
                # the same plan read back from its G-code program (arcs as G2/G3, helices as
                # descending arcs, 4 decimals) gives the same figures
                with open(request) as fh:
                    req = json.load(fh)
                with open(nc) as fh:
                    gsim, _ = E.simulate(req, E.moves_from_gcode(fh.read()), R=R)
                g = gsim.report()
                j = rep["job"]
                if abs(g["job"]["length"] - j["length"]) > 1e-5 * j["length"]:
                    f.append("G-code cutting length %.4f != %.4f" % (g["job"]["length"],
                                                                    j["length"]))
                for k in ("max", "p50", "p95"):
                    if abs(g["job"][k] - j[k]) > 0.5:
                        f.append("G-code %s %.3f != %.3f" % (k, g["job"][k], j[k]))
                if g["retracts"] != rep["retracts"] or g["residual_area"] > 1.0:
                    f.append("G-code retracts %d (passes %d), residual %.3f" % (
                        g["retracts"], rep["retracts"], g["residual_area"]))
                failures += ["%s: %s" % (os.path.basename(request), x) for x in f]
        else:
            h = subprocess.run([a.pocket, "generate", "--help"], capture_output=True, text=True,
                               timeout=60)
            if "--max-engagement" not in h.stdout + h.stderr:
                print("SKIPPED: `pocket generate --help` has no --max-engagement (issue 23's "
                      "planner is not built in)")
                return SKIP
            for request, R in cases:
                for limit in (60.0, 90.0):
                    S = round(R * (1 - math.cos(math.radians(limit))), 9)
                    run(a.pocket, request, R, S, out, ["--max-engagement", repr(limit)])
                    # finer than the planner's: cell R/60, 720 angles, samples every R/20
                    rep, f = check(E, request, out, R, R / 60.0, limit)
                    j = rep["job"]
                    if j["max"] > limit + 2.0:
                        f.append("max engagement %.3f > limit %g + 2" % (j["max"], limit))
                    if j["slot_fraction"] > 0:
                        f.append("slots over %.4f of the cutting length" % j["slot_fraction"])
                    failures += ["%s limit %g: %s" % (os.path.basename(request), limit, x)
                                 for x in f]
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
