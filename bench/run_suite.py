#!/usr/bin/python3
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""run_suite: the benchmark suite of issue 7, in one run (bench/run.sh builds
the programs and calls this). Measures, medians of --repeats runs:

  ours     speed_bench per scheme on the point-source box and the Fig. 10
           pocket, grids from 1e4 to 1.6e7 nodes (a child process per run,
           so that its peak resident memory is its own), and on the many-
           islands pocket at the default grid;
  skfmm    skfmm_bench.py, orders 1 and 2, on the same grids, plus
           find_contours for the same levels (one process per repeat, peak
           memory reset between orders), each repeat run right before ours on
           the same grid: the ratios compare runs of the same minute;
  growth   the grids nearest 1e5 and 1.6e7 nodes again, per case and scheme,
           in --repeats back-to-back pairs: the growth target is judged on
           the median of the pairs' ratios;
  clipper  clipper_bench, repeated (and direct) offsetting on Fig. 10 and the
           many-islands pocket;
  errors   accuracy_bench (vertex errors per scheme and h on three pockets);
  pocketd  pocketd_first_level.py: time to the first streamed level through a
           real pocketd (built next to the bench programs), --repeats jobs on
           a running server after a fresh server's first.
  small    issue 27: Fig. 10 and three islands at the server-chosen h against
           Clipper repeated and direct (same-minute triples), the wavy pocket
           against GEOS (geos_bench.py) and Clipper, the fixed cost of a tiny
           job in process (fixed_cost_bench), small jobs through pocketd
           under load (load_bench) and the `pocket generate` process.

Writes every row (raw runs and medians) to <out>/suite.json, the figures the
docs/performance.md cites to <out>/summary.json, the plots <out>/time_vs_nodes.png and
<out>/error_vs_h.png, and prints a table per group with ratios (ours / peer)
and every target of the issue as MET or NOT MET with its numbers.

--smoke runs every program once on its smallest problem (seconds) into a
scratch directory: it proves the suite works, its numbers mean nothing.
"""

import argparse
import json
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SCHEMES = ["axis", "multi_stencil", "exact"]
# Point-source box [0, 50]^2: nodes per side (1.0e4 ... 1.6e7 nodes).
POINT_SIDES = [101, 201, 317, 633, 1001, 2001, 4001]
# Fig. 10 at h (GridFor adds 2 cells each side): 105^2 = 1.1e4 ... 4005^2 = 1.6e7.
FIG10_HS = [5.0, 2.5, 1.6, 0.8, 0.5, 0.25, 0.125]
FIG10_TARGET_H = 0.25  # 2005 x 2005 nodes
CHILD_TIMEOUT = 900  # seconds; no single run comes near it
# Issue 27's pockets at the server-chosen h, ours against Clipper.
SMALL_CASES = ["fig10", "three_islands"]
# fixed_cost_bench's items, in print order.
FIXED_ITEMS = ["job_seconds", "boundary_seconds", "plan_seconds", "initialize_seconds",
               "march_seconds", "contour_seconds", "certify_seconds", "rest_seconds"]
# The 10 x 10 square of fixed_cost_bench as a request (`pocket generate`).
SQUARE_REQUEST = {
    "label": "square", "toolRadius": 3, "stepover": 3, "gridResolution": 0,
    "scheme": "SCHEME_EXACT", "tolerance": 0.001,
    "pocket": {"boundary": {"segments": [
        {"line": {"start": {"x": a[0], "y": a[1]}, "end": {"x": b[0], "y": b[1]}}}
        for a, b in (((0, 0), (10, 0)), ((10, 0), (10, 10)), ((10, 10), (0, 10)),
                     ((0, 10), (0, 0)))]}}}


def spawn_seconds(cmd, runs):
    """Wall seconds of each of `runs` runs of cmd (stdout, stderr discarded)."""
    out = []
    with open(os.devnull, "wb") as null:
        for _ in range(runs):
            t = time.perf_counter()
            subprocess.run(cmd, check=True, stdout=null, stderr=null, timeout=CHILD_TIMEOUT)
            out.append(time.perf_counter() - t)
    return out


def cli_process_seconds(pocket, runs):
    """`pocket generate` on the square (embedded, JSON lines to a file), as a
    frontend shelling out pays it, beside `pocket --help` and /bin/true."""
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        request = os.path.join(tmp, "square.json")
        with open(request, "w") as f:
            json.dump(SQUARE_REQUEST, f)
        gen = spawn_seconds([pocket, "generate", "--input", request, "--output",
                             os.path.join(tmp, "square.jsonl")], runs)
        help_ = spawn_seconds([pocket, "--help"], runs)
    true = spawn_seconds(["/bin/true"], runs)
    return {"program": "pocket", "runs": runs, "min_seconds": min(gen),
            "median_seconds": statistics.median(gen), "help_min_seconds": min(help_),
            "true_min_seconds": min(true)}


def log(msg):
    print(msg, flush=True)


def run_json(cmd, env=None):
    """Runs cmd, returns the JSON objects it printed (one per line)."""
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=CHILD_TIMEOUT,
                         env=env)
    return [json.loads(line) for line in out.stdout.splitlines() if line.startswith("{")]


def median_row(rows):
    """Per-field median of numeric fields (the first row's value otherwise)."""
    m = dict(rows[0])
    for k, v in rows[0].items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            m[k] = statistics.median(r[k] for r in rows)
    m["repeats"] = len(rows)
    return m


def machine():
    model = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"nproc": os.cpu_count(), "cpu": model, "kernel": platform.release(),
            "load_average_at_start": os.getloadavg()}


class Suite:
    def __init__(self, args):
        self.a = args
        self.bin = args.bin_dir
        # Every timed child runs on the same CPU, ours and the peers alike:
        # the vCPUs of a virtual machine need not be equally fast (on the
        # project's 2-core VM one runs the same march up to ~60% slower than
        # the other, and which one changes), and a process lands on either at
        # random. Pinned, our job's second thread (the levels, ToolpathOptions::
        # level_thread_nodes) shares that CPU too, so our times are one core's.
        # On the whole-job target's grid, each repeat also runs scikit-fmm and
        # our job on both vCPUs (--both-cpus), reported beside the target.
        self.pin = []
        self.pin_both = []
        if args.cpu >= 0 and shutil.which("taskset"):
            self.pin = ["taskset", "-c", str(args.cpu)]
            if args.both_cpus:
                self.pin_both = ["taskset", "-c", args.both_cpus]
        self.rows = []  # every raw and median row
        self.med = {}  # key -> median row
        self.same_minute = {}  # (case, size) -> per repeat: scikit-fmm order 2 and ours

    # --- ours -------------------------------------------------------------
    def ours_cmd(self, case, scheme, size, pin=None):
        flag = ["--side", str(size)] if case == "point_source" else ["--h", repr(size)]
        return (self.pin if pin is None else pin) + [
            os.path.join(self.bin, "speed_bench"), "--case", case, "--scheme", scheme] + flag

    def finish(self, key, runs):
        for r in runs:
            r["row"] = "run"
        self.rows.extend(runs)
        m = median_row(runs)
        m["row"] = "median"
        self.rows.append(m)
        self.med[key] = m
        return m

    def ours(self, case, scheme, size):
        if ("ours", case, scheme, size) in self.med:
            return self.med[("ours", case, scheme, size)]
        runs = []
        for _ in range(self.a.repeats):
            runs.extend(run_json(self.ours_cmd(case, scheme, size)))
        return self.finish(("ours", case, scheme, size), runs)

    # --- scikit-fmm -------------------------------------------------------
    def skfmm_once(self, case, size, pin=None):
        """One scikit-fmm process: orders 1 and 2 once each."""
        cmd = (self.pin if pin is None else pin) + ["/usr/bin/python3", os.path.join(HERE, "skfmm_bench.py"), "--case",
                          case, "--repeats", "1", "--orders", "1,2"]
        cmd += ["--side", str(size)] if case == "point_source" else ["--h", repr(size)]
        # Large arrays straight from mmap and back, so that the peak memory
        # of each call is its own (glibc would otherwise keep freed arrays).
        env = dict(os.environ, MALLOC_MMAP_THRESHOLD_="65536")
        return run_json(cmd, env=env)

    def grid_runs(self, case, size):
        """Ours (every scheme) and scikit-fmm on one grid, interleaved: repeat
        k of each runs in the same minute as repeat k of the others, so that
        a slow spell of the machine (they come and go on a shared virtual
        machine) lands on both sides of a ratio rather than on one."""
        ours = {scheme: [] for scheme in SCHEMES}
        # The whole-job target's grid only: scikit-fmm and our exact job on
        # both vCPUs, back to back (not judged).
        both = self.pin_both and case == "fig10" and size == self.target_h
        peer, peer_both, ours_both = [], [], []
        for _ in range(self.a.repeats):
            peer.extend(self.skfmm_once(case, size))
            for scheme in SCHEMES:
                ours[scheme].extend(run_json(self.ours_cmd(case, scheme, size)))
            if both:
                peer_both.extend(r for r in self.skfmm_once(case, size, pin=self.pin_both)
                                 if r["order"] == 2)
                ours_both.extend(run_json(self.ours_cmd(case, "exact", size, pin=self.pin_both)))
        # Repeat k of each side, for the targets' same-minute ratios.
        o2_runs = [r for r in peer if r["order"] == 2]
        self.same_minute[(case, size)] = [
            {"order2": o2_runs[k], **{scheme: ours[scheme][k] for scheme in SCHEMES}}
            for k in range(min(len(o2_runs), *(len(ours[s]) for s in SCHEMES)))]
        if both:
            for r in peer_both + ours_both:
                r["both_cpus"] = True
            self.both_cpus_pairs = list(zip(peer_both, ours_both))
            self.finish(("ours_both_cpus", case, "exact", size), ours_both)
            self.finish(("skfmm_both_cpus", case, 2, size), peer_both)
        for scheme in SCHEMES:
            self.finish(("ours", case, scheme, size), ours[scheme])
        return {order: self.finish(("skfmm", case, order, size),
                                   [r for r in peer if r["order"] == order])
                for order in (1, 2)}

    def growth_ends(self, case, scheme, sizes):
        """The grid tables' median rows (and sizes) nearest 1e5 and 1.6e7
        nodes: the two ends of the growth target."""
        rows = [(self.med[("ours", case, scheme, s)], s) for s in sizes]
        return tuple(min(rows, key=lambda rs: abs(math.log(rs[0]["nodes"] / n)))
                     for n in (1e5, 1.6e7))

    def growth_pairs(self, case, scheme, sizes):
        """The growth target's two grids run back to back, --repeats times:
        each pair of runs is of the same minute, as each ratio to a peer is.
        The grid tables alone compare a 1e5-node run with a 1.6e7-node run
        taken minutes apart, and this machine's memory-bound speed changes
        from minute to minute by more than the bound allows (a 1.6e7-node
        march took 0.91 s in one minute and 1.2-1.6 s a few minutes later,
        the 1e5-node march 4.0-4.1 ms in both)."""
        (small, small_size), (big, big_size) = self.growth_ends(case, scheme, sizes)
        pairs = []
        for _ in range(self.a.repeats):
            lo = run_json(self.ours_cmd(case, scheme, small_size))[0]
            hi = run_json(self.ours_cmd(case, scheme, big_size))[0]
            pair = {"row": "growth_pair", "case": case, "scheme": scheme,
                    "small_nodes": lo["nodes"], "big_nodes": hi["nodes"]}
            for what in ("march_seconds", "total_seconds"):
                pair["small_" + what] = lo[what]
                pair["big_" + what] = hi[what]
                pair["growth_" + what] = (hi[what] / hi["nodes"]) / (lo[what] / lo["nodes"])
            pairs.append(pair)
        self.rows.extend(pairs)
        self.growth[(case, scheme)] = pairs
        log(f"  {case:12s} {scheme:>13s}: march x" +
            " ".join(f"{p['growth_march_seconds']:.2f}" for p in pairs) + ", whole job x" +
            " ".join(f"{p['growth_total_seconds']:.2f}" for p in pairs))

    # --- Clipper ----------------------------------------------------------
    def clipper(self, case, mode):
        cmd = self.pin + [os.path.join(self.bin, "clipper_bench"), "--case", case, "--mode", mode]
        runs = []
        for _ in range(self.a.repeats):
            runs.extend(run_json(cmd))
        for r in runs:
            r["row"] = "run"
        self.rows.extend(runs)
        m = median_row(runs)
        m["row"] = "median"
        self.rows.append(m)
        self.med[("clipper", case, mode)] = m
        return m

    # --- the run ----------------------------------------------------------
    def run(self):
        a = self.a
        sides = POINT_SIDES[:1] if a.smoke else POINT_SIDES
        hs = FIG10_HS[:1] if a.smoke else FIG10_HS
        self.target_h = FIG10_TARGET_H if not a.smoke else hs[0]
        islands_h = 4.0 if a.smoke else 0.0  # 0: the default grid (min(R, S)/4 for exact)
        t0 = time.time()

        log("== point source, ours vs scikit-fmm (march + find_contours at r = 2, 4, ..., 24)")
        self.grid_table("point_source", sides)
        log("== Fig. 10 pocket (R = 11, S = 22), ours (whole job) vs scikit-fmm + find_contours")
        self.grid_table("fig10", hs)

        self.growth = {}
        if not a.smoke:
            log("== growth: the grids nearest 1e5 and 1.6e7 nodes run in pairs, small then big")
            for case, sizes in (("point_source", sides), ("fig10", hs)):
                for scheme in SCHEMES:
                    self.growth_pairs(case, scheme, sizes)

        log("== many islands (400 64-gons, R = 3, S = 4, every level) and Fig. 10: ours vs Clipper")
        cases = [("fig10", FIG10_TARGET_H if not a.smoke else hs[0]),
                 ("many_islands", islands_h)]
        for case, h in cases:
            o = self.ours(case, "exact", h)
            log(f"  ours exact {case} h={o['h']:g}: {o['total_seconds']:.4f} s, "
                f"{o['levels']} levels, {o['contours']} loops, {o['vertices']} vertices, "
                f"max error {o['max_error']:.3g}")
            modes = ["repeated"] if a.smoke and case == "many_islands" else ["repeated", "direct"]
            if a.smoke and case == "many_islands":
                continue  # Clipper on 400 islands takes seconds: not a smoke test
            for mode in modes:
                c = self.clipper(case, mode)
                log(f"  clipper {mode:8s} {case}: {c['seconds']:.4f} s, {c['levels']} levels, "
                    f"{c['contours']} loops, {c['vertices']} vertices, max error "
                    f"{c['max_error']:.3g}; ours/clipper time {o['total_seconds'] / c['seconds']:.3f}")

        log("== time to the first streamed level through pocketd (Fig. 10, exact)")
        self.pocketd_first_level = None
        pocketd = os.path.join(self.bin, "..", "server", "pocketd")
        pocket = os.path.join(self.bin, "..", "client", "pocket")
        if os.path.exists(pocketd) and os.path.exists(pocket):
            cmd = ["/usr/bin/python3", os.path.join(HERE, "pocketd_first_level.py"),
                   "--pocketd", pocketd, "--pocket", pocket,
                   "--h", repr(FIG10_TARGET_H if not a.smoke else hs[0]),
                   "--repeats", str(a.repeats + 1)]
            p = run_json(cmd)[0]
            p["row"] = "pocketd_first_level"
            self.rows.append(p)
            self.pocketd_first_level = p
            log(f"  warm: first level {p['warm']['first_level']:.4f} s of "
                f"{p['warm']['job']:.4f} s ({100 * p['warm']['share']:.1f}%); cold "
                f"{100 * p['cold']['share']:.1f}%")
        else:
            log(f"  skipped: {pocketd} or {pocket} not built")

        self.small_jobs()

        log("== accuracy_bench (vertex error per scheme and h)")
        cmd = [os.path.join(self.bin, "accuracy_bench"), "--repeats", "1"]
        if a.smoke:
            cmd += ["--h", "2"]
        acc = run_json(cmd)
        for r in acc:
            r["row"] = "accuracy"
        self.rows.extend(acc)
        log(f"  {len(acc)} rows")
        if a.smoke:
            fmm = run_json([os.path.join(self.bin, "fmm_bench"), "--max-nodes", "3000",
                            "--repeats", "1"])
            log(f"  fmm_bench: {len(fmm)} rows")

        elapsed = time.time() - t0
        targets = self.targets(hs, sides)
        self.write(targets, elapsed)
        self.plots()
        log(f"== suite took {elapsed:.0f} s; results in {a.out}")
        return 0

    # --- small jobs (issue 27) ----------------------------------------------
    def small_jobs(self):
        """Small pockets at the server-chosen h against Clipper in the same
        minute (repeat k of each back to back), the fixed cost of a tiny job
        in process, small jobs through pocketd under load, and the `pocket`
        process for a tiny job."""
        a = self.a
        self.small = {}
        log("== small jobs at the server-chosen h (exact), ours vs Clipper repeated and direct")
        for case in SMALL_CASES:
            ours, rep, direct = [], [], []
            for _ in range(a.repeats):
                ours.extend(run_json(self.ours_cmd(case, "exact", 0.0)))
                rep.extend(run_json(self.pin + [os.path.join(self.bin, "clipper_bench"), "--case",
                                                case, "--mode", "repeated"]))
                direct.extend(run_json(self.pin + [os.path.join(self.bin, "clipper_bench"),
                                                   "--case", case, "--mode", "direct"]))
            o = self.finish(("ours_default_h", case, "exact"), ours)
            c = self.finish(("clipper", case, "repeated"), rep)
            d = self.finish(("clipper", case, "direct"), direct)
            pairs = [{"ours": x["total_seconds"], "repeated": y["seconds"], "direct": z["seconds"]}
                     for x, y, z in zip(ours, rep, direct)]
            self.small[case] = pairs
            log(f"  {case:14s} h={o['h']:g} ({o['nodes']:.0f} nodes): ours {o['total_seconds']:.4f} s "
                f"(certify {o['certify_seconds']:.4f}), {o['levels']} levels, {o['contours']} loops, "
                f"error {o['max_error']:.3g}; Clipper repeated {c['seconds']:.4f} s, direct "
                f"{d['seconds']:.4f} s ({c['contours']} / {d['contours']} loops, error "
                f"{c['max_error']:.3g} / {d['max_error']:.3g})")

        self.wavy = None
        if not a.smoke:
            # Clipper 6.4 takes about a minute a run here: one run of each mode.
            log("== wavy boundary (8000 vertices, R = 1, S = 2, 49 levels): ours vs GEOS and Clipper")
            ours = []
            geos = []
            for _ in range(a.repeats):
                ours.extend(run_json(self.ours_cmd("wavy", "exact", 0.0)))
                geos.extend(run_json(self.pin + ["/usr/bin/python3", os.path.join(HERE, "geos_bench.py"),
                                                 "--mode", "direct"]))
            o = self.finish(("ours_default_h", "wavy", "exact"), ours)
            g = self.finish(("geos", "wavy", "direct"), geos)
            clip = {}
            for mode in ("direct", "repeated"):
                clip[mode] = self.finish(("clipper", "wavy", mode), run_json(
                    self.pin + [os.path.join(self.bin, "clipper_bench"), "--case", "wavy", "--mode", mode]))
            self.wavy = {"ours": o, "geos": g, "clipper": clip}
            log(f"  ours {o['total_seconds']:.3f} s (h = {o['h']:g}, certify {o['certify_seconds']:.3f} s, "
                f"{o['levels']} levels, error {o['max_error']:.3g}); GEOS {g['seconds']:.3f} s "
                f"(error {g['max_error']:.3g}); Clipper direct {clip['direct']['seconds']:.3f} s, "
                f"repeated {clip['repeated']['seconds']:.3f} s")

        log("== fixed cost of a tiny job in process (10 x 10 square, R = S = 3, one level)")
        cmd = self.pin + [os.path.join(self.bin, "fixed_cost_bench")]
        if a.smoke:
            cmd += ["--repeats", "5", "--warmup", "1"]
        fixed = []
        for _ in range(a.repeats):
            fixed.extend(run_json(cmd))
        self.fixed = self.finish(("fixed_cost", "square"), fixed)
        f = self.fixed
        log("  " + ", ".join(f"{k[:-8]} {1e3 * f[k]:.4f}" for k in FIXED_ITEMS) + " ms (warm, min "
            f"per run, median of {len(fixed)} runs); first job of a process "
            f"{1e3 * f['first_job_seconds']:.3f} ms")

        log("== small jobs through pocketd (Fig. 10 at the default h, 8 clients, 2 workers)")
        self.load = None
        pocketd = os.path.join(self.bin, "..", "server", "pocketd")
        if os.path.exists(pocketd) and os.path.exists(os.path.join(self.bin, "load_bench")):
            # Not pinned: pocketd's two workers are meant to use both cores.
            cmd = [os.path.join(self.bin, "load_bench"), "--pocketd", pocketd, "--clients", "8",
                   "--workers", "2"] + (["--seconds", "1", "--warmup", "0"] if a.smoke else
                                        ["--seconds", "10", "--warmup", "2"])
            self.load = run_json(cmd)[0]
            self.load["row"] = "load_bench"
            self.rows.append(self.load)
            l = self.load
            log(f"  {l['ok']} jobs in {l['seconds']:.1f} s: {l['jobs_per_second']:.1f} jobs/s, "
                f"p50 {1e3 * l['p50_seconds']:.1f} ms, p99 {1e3 * l['p99_seconds']:.1f} ms")
        else:
            log(f"  skipped: {pocketd} or load_bench not built")

        log("== `pocket generate` process, 10 x 10 square (wall, min of 10)")
        self.cli = None
        pocket = os.path.join(self.bin, "..", "client", "pocket")
        if os.path.exists(pocket):
            self.cli = cli_process_seconds(pocket, 2 if a.smoke else 10)
            self.cli["row"] = "cli_process"
            self.rows.append(self.cli)
            log(f"  min {1e3 * self.cli['min_seconds']:.1f} ms, median "
                f"{1e3 * self.cli['median_seconds']:.1f} ms; `pocket --help` min "
                f"{1e3 * self.cli['help_min_seconds']:.1f} ms, /bin/true min "
                f"{1e3 * self.cli['true_min_seconds']:.1f} ms")
        else:
            log(f"  skipped: {pocket} not built")

    def small_targets(self, add):
        """The targets of issue 27."""
        for case in SMALL_CASES:
            pairs = self.small.get(case, [])
            if not pairs:
                continue
            o = self.med[("ours_default_h", case, "exact")]
            c = self.med[("clipper", case, "repeated")]
            d = self.med[("clipper", case, "direct")]
            vs_rep = statistics.median(p["repeated"] / p["ours"] for p in pairs)
            vs_dir = statistics.median(p["direct"] / p["ours"] for p in pairs)
            detail = (f"same-minute pairs: Clipper repeated / ours {vs_rep:.2f}x, direct / ours "
                      f"{vs_dir:.2f}x (median of {len(pairs)}); medians ours {o['total_seconds']:.4f} s "
                      f"(h = {o['h']:g}, {o['nodes']:.0f} nodes, certify {o['certify_seconds']:.4f} s, "
                      f"error {o['max_error']:.3g}), Clipper repeated {c['seconds']:.4f} s, direct "
                      f"{d['seconds']:.4f} s (error {c['max_error']:.3g} / {d['max_error']:.3g})")
            add(f"{case} at the server-chosen h: whole job faster than Clipper repeated "
                "offsetting, within 2x of its direct offsets",
                vs_rep > 1.0 and vs_dir >= 0.5, detail)
        if ("clipper", "many_islands", "direct") in self.med:
            o = self.med[("ours", "many_islands", "exact", 0.0)]
            d = self.med[("clipper", "many_islands", "direct")]
            add("many islands: faster than Clipper's direct offsets too",
                o["total_seconds"] < d["seconds"],
                f"ours {o['total_seconds']:.4f} s, Clipper direct {d['seconds']:.4f} s: "
                f"{d['seconds'] / o['total_seconds']:.2f}x")
        w = getattr(self, "wavy", None)
        if w is not None:
            o, g, c = w["ours"], w["geos"], w["clipper"]
            peer = min(g["seconds"], c["direct"]["seconds"], c["repeated"]["seconds"])
            add("wavy boundary (8000 vertices, 49 levels): faster than GEOS buffer and Clipper",
                o["total_seconds"] < peer,
                f"ours {o['total_seconds']:.3f} s (median of {o['repeats']}; certify "
                f"{o['certify_seconds']:.3f} s, error {o['max_error']:.3g}); GEOS {g['seconds']:.3f} s "
                f"(median of {g['repeats']}, error {g['max_error']:.3g}); Clipper direct "
                f"{c['direct']['seconds']:.3f} s, repeated {c['repeated']['seconds']:.3f} s (one run "
                f"each, error {c['direct']['max_error']:.3g})")
        f = getattr(self, "fixed", None)
        if f is not None:
            add("fixed cost per job (10 x 10 square, one level, in process) < 0.5 ms",
                f["job_seconds"] < 5e-4,
                f"warm job {1e3 * f['job_seconds']:.4f} ms (min of each run's jobs, median of "
                f"{f['repeats']} runs): " + ", ".join(
                    f"{k[:-8]} {1e3 * f[k]:.4f}" for k in FIXED_ITEMS[1:]) +
                f" ms; through RunJob (proto in and out) {1e3 * f['run_job_seconds']:.4f} ms; "
                f"the first job of a process {1e3 * f['first_job_seconds']:.3f} ms")
        l = getattr(self, "load", None)
        if l is not None:
            add("pocketd, Fig. 10 at the default h, 8 clients on 2 workers: >= 150 jobs/s and "
                "p99 <= 25 ms",
                l["jobs_per_second"] >= 150 and l["p99_seconds"] <= 0.025 and l["violations"] == 0,
                f"{l['jobs_per_second']:.1f} jobs/s ({l['ok']} of {l['calls']} calls OK in "
                f"{l['seconds']:.1f} s), p50 {1e3 * l['p50_seconds']:.1f} ms, p99 "
                f"{1e3 * l['p99_seconds']:.1f} ms, max {1e3 * l['max_seconds']:.1f} ms")
        cli = getattr(self, "cli", None)
        if cli is not None:
            add("`pocket generate` process, 10 x 10 square: <= 15 ms wall",
                cli["min_seconds"] <= 0.015,
                f"min {1e3 * cli['min_seconds']:.1f} ms, median {1e3 * cli['median_seconds']:.1f} ms "
                f"of {cli['runs']}; `pocket --help` min {1e3 * cli['help_min_seconds']:.1f} ms, "
                f"/bin/true min {1e3 * cli['true_min_seconds']:.1f} ms")

    def grid_table(self, case, sizes):
        log(f"  {'nodes':>9s} {'scheme':>13s} {'init':>8s} {'march':>8s} {'contour':>8s} "
            f"{'total':>8s} {'Mnode/s':>8s} {'B/node':>7s} {'max err':>9s} | "
            f"{'skfmm o1':>8s} {'skfmm o2':>8s} {'+contours':>9s} {'o2 err':>9s} | "
            f"{'o2/ours march':>13s} {'o2+fc/ours':>10s}")
        for size in sizes:
            peers = self.grid_runs(case, size)
            o2 = peers[2]
            for scheme in SCHEMES:
                o = self.ours(case, scheme, size)
                init_march = o["init_seconds"] + o["march_seconds"]
                log(f"  {o['nodes']:9.0f} {scheme:>13s} {o['init_seconds']:8.4f} "
                    f"{o['march_seconds']:8.4f} {o['contour_seconds']:8.4f} "
                    f"{o['total_seconds']:8.4f} {o['nodes'] / o['march_seconds'] / 1e6:8.2f} "
                    f"{o['bytes_per_node']:7.2f} {o['max_error']:9.3g} | "
                    f"{peers[1]['distance_seconds']:8.4f} {o2['distance_seconds']:8.4f} "
                    f"{o2['contour_seconds']:9.4f} {o2['max_error']:9.3g} | "
                    f"{o2['distance_seconds'] / init_march:13.2f} "
                    f"{o2['total_seconds'] / o['total_seconds']:10.2f}")

    # --- targets ----------------------------------------------------------
    def targets(self, hs, sides):
        a = self.a
        t = []
        h = FIG10_TARGET_H if not a.smoke else hs[0]
        o2 = self.med[("skfmm", "fig10", 2, h)]
        peer_rate = o2["nodes"] / o2["distance_seconds"]

        def add(name, met, detail):
            t.append({"target": name, "met": bool(met), "detail": detail})

        # The speed ratios are judged as the growth target is: the median of
        # the ratios of same-minute runs (repeat k of scikit-fmm against
        # repeat k of ours, run back to back). The ratio of the two sides'
        # medians is printed too; on this machine it can pair one side's
        # fast minute with the other's slow one (docs/performance.md).
        pairs = self.same_minute.get(("fig10", h), [])

        def same_minute(ratio):
            values = sorted(ratio(p) for p in pairs)
            return (statistics.median(values), values[0], values[-1]) if values else (0, 0, 0)

        def init_march(r):
            return r["init_seconds"] + r["march_seconds"]

        for scheme, need in (("exact", 10.0), ("multi_stencil", 5.0)):
            o = self.med[("ours", "fig10", scheme, h)]
            rate = o["nodes"] / (o["init_seconds"] + o["march_seconds"])
            march_rate = o["nodes"] / o["march_seconds"]
            ratio, lo, hi = same_minute(
                lambda p: p["order2"]["distance_seconds"] / init_march(p[scheme]))
            add(f"march Fig. 10 {o['nodes']:.0f} nodes, {scheme} >= {need:g}x scikit-fmm order 2 "
                "nodes/s",
                ratio >= need,
                f"same-minute pairs {ratio:.2f}x (median of {len(pairs)}, {lo:.2f}-{hi:.2f}x), "
                f"initialization + march; medians ours {rate / 1e6:.2f} Mnode/s "
                f"({march_rate / 1e6:.2f} march alone), scikit-fmm order 2 "
                f"{peer_rate / 1e6:.3f} Mnode/s: {rate / peer_rate:.2f}x "
                f"({march_rate / peer_rate:.2f}x march alone)")

        o = self.med[("ours", "fig10", "exact", h)]
        peer = o2["distance_seconds"] + o2["contour_seconds"]
        ratio, lo, hi = same_minute(
            lambda p: (p["order2"]["distance_seconds"] + p["order2"]["contour_seconds"]) /
            p["exact"]["total_seconds"])
        add("whole job Fig. 10 h = 0.25 (exact) >= 10x faster than scikit-fmm order 2 + "
            "find_contours, at lower error",
            ratio >= 10 and o["max_error"] < o2["max_error"],
            f"same-minute pairs {ratio:.2f}x (median of {len(pairs)}, {lo:.2f}-{hi:.2f}x); "
            f"medians ours {o['total_seconds']:.4f} s, max vertex error {o['max_error']:.3g}; "
            f"peer {peer:.4f} s ({o2['distance_seconds']:.4f} + {o2['contour_seconds']:.4f}), "
            f"max vertex error {o2['max_error']:.3g}: {peer / o['total_seconds']:.2f}x"
            + self.both_cpus_detail())

        if ("clipper", "many_islands", "repeated") in self.med:
            o = self.med[("ours", "many_islands", "exact", 0.0)]
            c = self.med[("clipper", "many_islands", "repeated")]
            add("many islands: faster than Clipper repeated offsetting, every level",
                o["total_seconds"] < c["seconds"],
                f"ours {o['total_seconds']:.4f} s ({o['levels']} levels, {o['contours']} loops, "
                f"max error {o['max_error']:.3g}), Clipper {c['seconds']:.4f} s ({c['levels']} "
                f"levels, {c['contours']} loops, max error {c['max_error']:.3g}): "
                f"{c['seconds'] / o['total_seconds']:.2f}x")

        for scheme, cap in (("multi_stencil", 16.0), ("exact", 24.0)):
            worst = []
            for case, sizes in (("fig10", hs), ("point_source", sides)):
                for size in sizes:
                    o = self.med[("ours", case, scheme, size)]
                    if o["nodes"] >= 1e6 or a.smoke:
                        worst.append((o["bytes_per_node"], case, o["nodes"]))
            b, case, n = max(worst)
            add(f"memory {scheme} <= {cap:g} bytes per node (peak RSS, grids >= 1e6 nodes)",
                b <= cap, f"largest {b:.2f} B/node ({case}, {n:.0f} nodes)")

        o = self.med[("ours", "fig10", "exact", h)]
        share = o["first_level_seconds"] / o["total_seconds"]
        in_process = (f"in-process LevelSink {o['first_level_seconds']:.4f} s of "
                      f"{o['total_seconds']:.4f} s = {100 * share:.1f}%")
        p = self.pocketd_first_level
        if p is None:
            add(f"time to first level <= 20% of the job through pocketd, Fig. 10 h = {h:g}",
                False, f"pocketd or pocket not found next to {self.bin}; {in_process}")
        else:
            w, c = p["warm"], p["cold"]
            add(f"time to first level <= 20% of the job through pocketd, Fig. 10 h = {h:g} "
                f"(median of {p['repeats'] - 1} jobs on a running server)",
                w["share"] <= 0.2,
                f"first level {w['first_level']:.4f} s of {w['job']:.4f} s = "
                f"{100 * w['share']:.1f}%; a fresh server's first job {100 * c['share']:.1f}%; "
                f"{in_process}")

        self.small_targets(add)

        if not a.smoke:
            lo, hi = 1e5, 1.6e7
            bound = math.log(hi) / math.log(lo)
            for case, sizes in (("point_source", sides), ("fig10", hs)):
                for scheme in SCHEMES:
                    # Judged on the same-minute pairs (growth_pairs); the
                    # grid tables' medians, minutes apart, are shown beside.
                    pairs = self.growth[(case, scheme)]
                    (small, _), (big, _) = self.growth_ends(case, scheme, sizes)
                    for what in ("march_seconds", "total_seconds"):
                        g = statistics.median(p["growth_" + what] for p in pairs)
                        apart = (big[what] / big["nodes"]) / (small[what] / small["nodes"])
                        gl = math.log(big["nodes"]) / math.log(small["nodes"])
                        add(f"growth {case} {scheme} {what.split('_')[0]}: time per node "
                            f"{small['nodes']:.0f} -> {big['nodes']:.0f} nodes grows <= log N",
                            g <= gl,
                            f"time per node x{g:.3f} (median of {len(pairs)} same-minute pairs, "
                            f"x{min(p['growth_' + what] for p in pairs):.2f}-"
                            f"x{max(p['growth_' + what] for p in pairs):.2f}; the grid tables' "
                            f"medians x{apart:.3f}), log N x{gl:.3f} (bound {bound:.3f} for "
                            "1e5 -> 1.6e7)")
        log("== targets")
        for x in t:
            log(f"  {'MET    ' if x['met'] else 'NOT MET'}  {x['target']}: {x['detail']}")
        return t

    def both_cpus_detail(self):
        """The whole job on both vCPUs (not judged), for the target's detail."""
        pairs = getattr(self, "both_cpus_pairs", [])
        if not pairs:
            return ""
        ratios = sorted((p["distance_seconds"] + p["contour_seconds"]) / o["total_seconds"]
                        for p, o in pairs)
        ours = statistics.median(o["total_seconds"] for _, o in pairs)
        peer = statistics.median(p["distance_seconds"] + p["contour_seconds"] for p, _ in pairs)
        return (f"; on both vCPUs (taskset -c {self.a.both_cpus}, our levels on a second "
                f"thread; not judged): same-minute pairs {statistics.median(ratios):.2f}x "
                f"({ratios[0]:.2f}-{ratios[-1]:.2f}x), medians ours {ours:.4f} s, peer "
                f"{peer:.4f} s")

    # --- output -----------------------------------------------------------
    def write(self, targets, elapsed):
        a = self.a
        os.makedirs(a.out, exist_ok=True)
        meta = {"machine": machine(), "repeats": a.repeats, "smoke": a.smoke,
                "pinned_cpu": a.cpu if self.pin else None,
                "both_cpus": a.both_cpus if self.pin_both else None,
                "seconds": elapsed, "command": "bench/run.sh" + (" --smoke" if a.smoke else "")}
        with open(os.path.join(a.out, "suite.json"), "w") as f:
            json.dump({"meta": meta, "targets": targets, "rows": self.rows}, f, indent=1)
        # The small file the numbers of docs/performance.md come from: medians only.
        keep = ("case", "scheme", "order", "mode", "h", "nodes", "init_seconds", "march_seconds",
                "contour_seconds", "total_seconds", "first_level_seconds", "distance_seconds",
                "seconds", "levels", "contours", "vertices", "max_error", "mean_error",
                "bytes_per_node", "repeats")
        med = []
        for key, r in self.med.items():
            row = {"program": key[0]}
            row.update({k: r[k] for k in keep if k in r})
            med.append(row)
        with open(os.path.join(a.out, "summary.json"), "w") as f:
            json.dump({"meta": meta, "targets": targets, "medians": med}, f, indent=1)

    def plots(self):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        a = self.a
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
        for ax, case, title in ((axes[0], "point_source", "point source (march)"),
                                (axes[1], "fig10", "Fig. 10 pocket (whole job)")):
            keyed = [k for k in self.med if k[1] == case and k[0] in ("ours", "skfmm")]
            sizes = sorted({k[3] for k in keyed})
            if not sizes:
                continue
            field = "march_seconds" if case == "point_source" else "total_seconds"
            for scheme, style in zip(SCHEMES, ("o-", "s-", "^-")):
                pts = sorted((self.med[("ours", case, scheme, s)]["nodes"],
                              self.med[("ours", case, scheme, s)][field]) for s in sizes)
                ax.loglog(*zip(*pts), style, label=f"ours {scheme}")
            for order, style in ((1, "x--"), (2, "+--")):
                pts = sorted((self.med[("skfmm", case, order, s)]["nodes"],
                              self.med[("skfmm", case, order, s)]["distance_seconds"] +
                              (self.med[("skfmm", case, order, s)]["contour_seconds"]
                               if case == "fig10" else 0.0)) for s in sizes)
                ax.loglog(*zip(*pts), style,
                          label=f"scikit-fmm order {order}" + (" + find_contours"
                                                               if case == "fig10" else ""))
            # N log N through our exact scheme's largest point.
            ref = max(((self.med[("ours", case, "exact", s)]["nodes"],
                        self.med[("ours", case, "exact", s)][field]) for s in sizes))
            xs = [self.med[("ours", case, "exact", s)]["nodes"] for s in sizes]
            xs.sort()
            c = ref[1] / (ref[0] * math.log(ref[0]))
            ax.loglog(xs, [c * x * math.log(x) for x in xs], "k:", label="N log N")
            ax.set_xlabel("grid nodes N")
            ax.set_ylabel("seconds (median of %d)" % a.repeats)
            ax.set_title(title)
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "time_vs_nodes.png"), dpi=110)
        plt.close(fig)

        fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
        ax = axes[0]
        keyed = sorted({k[3] for k in self.med if k[1] == "point_source" and k[0] == "ours"})
        for scheme, style in zip(SCHEMES, ("o-", "s-", "^-")):
            pts = sorted((self.med[("ours", "point_source", scheme, s)]["h"],
                          max(self.med[("ours", "point_source", scheme, s)]["mean_error"], 1e-17))
                         for s in keyed)
            ax.loglog(*zip(*pts), style, label=f"ours {scheme}")
        for order, style in ((1, "x--"), (2, "+--")):
            pts = sorted((self.med[("skfmm", "point_source", order, s)]["h"],
                          self.med[("skfmm", "point_source", order, s)]["mean_error"])
                         for s in keyed)
            ax.loglog(*zip(*pts), style, label=f"scikit-fmm order {order}")
        ax.set_xlabel("h")
        ax.set_ylabel("mean |phi - exact| over all nodes")
        ax.set_title("point source: field error")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)

        ax = axes[1]
        acc = [r for r in self.rows if r.get("row") == "accuracy"]
        fig10 = sorted({k[3] for k in self.med if k[1] == "fig10" and k[0] == "ours"})
        for scheme, style in zip(SCHEMES, ("o-", "s-", "^-")):
            pts = sorted((self.med[("ours", "fig10", scheme, s)]["h"],
                          max(self.med[("ours", "fig10", scheme, s)]["max_error"], 1e-17))
                         for s in fig10)
            ax.loglog(*zip(*pts), style, label=f"ours {scheme}, Fig. 10")
            for pocket, ps in (("three_islands", ":"), ("nurbs", "-.")):
                q = sorted((r["h"], max(r["max_error"], 1e-17)) for r in acc
                           if r["pocket"] == pocket and r["scheme"] == scheme)
                if q:
                    ax.loglog(*zip(*q), style[0] + ps, alpha=0.5,
                              label=f"ours {scheme}, {pocket}")
        for order, style in ((1, "x--"), (2, "+--")):
            pts = sorted((self.med[("skfmm", "fig10", order, s)]["h"],
                          self.med[("skfmm", "fig10", order, s)]["max_error"]) for s in fig10)
            ax.loglog(*zip(*pts), style, label=f"scikit-fmm order {order} + find_contours, Fig. 10")
        ax.set_xlabel("h")
        ax.set_ylabel("max |phi_exact(vertex) - offset|")
        ax.set_title("toolpath vertices: error")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "error_vs_h.png"), dpi=110)
        plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--bin-dir", required=True, help="directory holding the bench programs")
    p.add_argument("--out", required=True, help="directory for suite.json, summary.json, plots")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--smoke", action="store_true")
    p.add_argument("--cpu", type=int, default=0,
                   help="CPU every timed run is pinned to (taskset); -1: not pinned")
    p.add_argument("--both-cpus", default="0,1",
                   help="the CPUs (a taskset list) of the extra whole-job runs on two vCPUs; "
                        "empty: none")
    a = p.parse_args()
    if a.smoke:
        a.repeats = 1
    log(f"machine: {machine()}")
    return Suite(a).run()


if __name__ == "__main__":
    sys.exit(main())
