#!/usr/bin/env bash
# measure-memory.sh: measures pocketd's peak resident memory for one job as a
# function of the grid size, per scheme, to size a replica (see
# docs/deployment.md). For each scheme and grid spacing it starts a fresh pocketd
# (--workers=1) on a free loopback port, reads its VmHWM (peak RSS) once it
# serves (the idle baseline), runs one job with `pocket generate --grid H`,
# reads VmHWM again, stops the server with SIGTERM and prints one row:
#   scheme  h  grid_nodes  idle_kib  peak_kib  (peak-idle)/nodes bytes
# then a least-squares fit peak = a + b * nodes per scheme (b: bytes/node).
# Usage: docker/measure-memory.sh BUILD_DIR [INPUT] [GRID_SPACINGS...]
#   BUILD_DIR  holds server/pocketd and client/pocket (a Release build)
#   INPUT      default examples/fig10_two_islands.json (500 x 500 mm)
#   spacings   default 2 1 0.5 0.25 0.125 (the last: 4005^2 = 16.0 M nodes)
# POCKET_GENERATE_ARGS adds `pocket generate` flags (e.g. "--tool-radius 3
# --stepover 4" for a drawing).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:?usage: measure-memory.sh BUILD_DIR [INPUT] [GRID_SPACINGS...]}
input=${2:-examples/fig10_two_islands.json}
shift $(($# >= 2 ? 2 : 1))
spacings=("$@")
[[ ${#spacings[@]} -gt 0 ]] || spacings=(2 1 0.5 0.25 0.125)
pocketd=$build/server/pocketd
pocket=$build/client/pocket

work=$(mktemp -d "${TMPDIR:-/tmp}/pocketing-mem.XXXXXX")
server_pid=
cleanup() {
  if [[ -n "$server_pid" ]]; then kill -KILL "$server_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

hwm_kib() { awk '/^VmHWM:/ {print $2}' "/proc/$1/status"; }

rows=$work/rows
: >"$rows"
printf '%-14s %7s %10s %9s %9s %9s\n' scheme h nodes idle_KiB peak_KiB B/node
for scheme in axis multi_stencil exact; do
  for h in "${spacings[@]}"; do
    rm -f "$work/port"
    "$pocketd" --listen=127.0.0.1:0 --port-file="$work/port" --workers=1 --queue=0 \
      --max-grid-nodes=100000000 --log-level=warn 2>"$work/log" &
    server_pid=$!
    for _ in $(seq 1 200); do
      [[ -s "$work/port" ]] && break
      sleep 0.05
    done
    [[ -s "$work/port" ]] || { cat "$work/log" >&2; exit 1; }
    address=127.0.0.1:$(cat "$work/port")
    "$pocket" health --server "$address" --timeout 10 >/dev/null
    idle=$(hwm_kib "$server_pid")
    "$pocket" generate --server "$address" --input "$input" --scheme "$scheme" --grid "$h" \
      ${POCKET_GENERATE_ARGS:-} --output "$work/out.jsonl" >/dev/null 2>"$work/client.log"
    peak=$(hwm_kib "$server_pid")
    nodes=$(grep -o '"gridNodes":"[0-9]*"' "$work/out.jsonl" | grep -o '[0-9]*')
    kill -TERM "$server_pid"
    wait "$server_pid"
    server_pid=
    per_node=$(awk -v p="$peak" -v i="$idle" -v n="$nodes" 'BEGIN {printf "%.1f", (p - i) * 1024 / n}')
    printf '%-14s %7s %10s %9s %9s %9s\n' "$scheme" "$h" "$nodes" "$idle" "$peak" "$per_node"
    echo "$scheme $nodes $peak" >>"$rows"
  done
done

echo
echo "least-squares fit per scheme: peak RSS = a + b * nodes"
awk '
  { n[$1]++; sx[$1] += $2; sy[$1] += $3 * 1024; sxx[$1] += $2 * $2; sxy[$1] += $2 * $3 * 1024 }
  END {
    for (s in n) {
      b = (n[s] * sxy[s] - sx[s] * sy[s]) / (n[s] * sxx[s] - sx[s] * sx[s])
      a = (sy[s] - b * sx[s]) / n[s]
      printf "  %-14s a = %6.1f MiB  b = %6.1f bytes/node\n", s, a / 1048576, b
    }
  }' "$rows"
