#!/usr/bin/env bash
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
#
# run.sh: the benchmark suite in one command (issue 7). Builds the benchmark
# programs in Release in their own build directory, then runs
# bench/run_suite.py: our solver against scikit-fmm (+ scikit-image
# find_contours) and Clipper, medians of 5, ratios, every target of the issue
# as MET / NOT MET, a JSON file of all rows and two plots in bench/results/.
# Every timed run is pinned to CPU 0 (see run_suite.py --cpu), ours and the
# peers alike. About 9 minutes on a 2-core machine (512 s measured).
#
# Usage: bench/run.sh [--smoke] [--build-dir DIR] [--bin-dir DIR] [--out DIR]
#   --smoke      every program once on its smallest problem (seconds); results
#                go to a scratch directory, not bench/results/
#   --build-dir  where to build (default: build-bench at the repository root)
#   --bin-dir    use the programs already built there (DIR/bench); no build
#   --out        where results go
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${root}/build-bench"
bin=""
out=""
smoke=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --smoke) smoke=(--smoke) ;;
    --build-dir) build="$2"; shift ;;
    --bin-dir) bin="$2"; shift ;;
    --out) out="$2"; shift ;;
    *) echo "usage: bench/run.sh [--smoke] [--build-dir DIR] [--bin-dir DIR] [--out DIR]" >&2
       exit 2 ;;
  esac
  shift
done

if [[ -z "${bin}" ]]; then
  cmake -S "${root}" -B "${build}" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DPOCKETING_BUILD_TESTS=OFF > "${build}.configure.log" 2>&1 ||
    { cat "${build}.configure.log" >&2; exit 1; }
  ninja -C "${build}" speed_bench clipper_bench fmm_bench accuracy_bench fixed_cost_bench \
    load_bench jsonl_bench pocketd pocket
  bin="${build}/bench"
fi
if [[ -z "${out}" ]]; then
  if [[ ${#smoke[@]} -gt 0 ]]; then out="${bin}/smoke-results"; else out="${root}/bench/results"; fi
fi
exec /usr/bin/python3 "${root}/bench/run_suite.py" --bin-dir "${bin}" --out "${out}" "${smoke[@]}"
