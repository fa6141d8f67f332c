#!/usr/bin/env bash
# demo.sh: installs what the build needs, builds Release, starts pocketd on a
# free loopback port, runs `pocket` on the bundled DXF (examples/bracket.dxf:
# lines, arcs, a bulge polyline and a spline island) and writes
# out/toolpath.svg (and toolpath.png, rendered by rsvg-convert), out/toolpath.nc
# and out/toolpath.jsonl, then stops the server with SIGTERM (it drains and
# exits 0) and prints where they are.
# Usage: scripts/demo.sh [extra pocket generate flags, e.g. --scheme axis]
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

scripts/install-deps.sh

# POCKETING_BUILD_DIR and POCKETING_OUT_DIR override where it builds and writes.
build="${POCKETING_BUILD_DIR:-$root/build/release}"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPOCKETING_BUILD_TESTS=OFF \
  -DPOCKETING_BUILD_BENCH=OFF >/dev/null
ninja -C "$build" pocketd pocket

out="${POCKETING_OUT_DIR:-$root/out}"
mkdir -p "$out"
port_file=$(mktemp "${TMPDIR:-/tmp}/pocketd-port.XXXXXX")
rm -f "$port_file"
log="$out/pocketd.log"

"$build/server/pocketd" --listen=127.0.0.1:0 --port-file="$port_file" --workers=2 --grace=30 \
  2>"$log" &
server_pid=$!
server_status=0
stop_server() {
  if [[ -n "${server_pid:-}" ]] && kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid"
    # Bounded wait: the drain grace is 30 s.
    for _ in $(seq 1 400); do
      kill -0 "$server_pid" 2>/dev/null || break
      sleep 0.1
    done
    if kill -0 "$server_pid" 2>/dev/null; then
      echo "demo.sh: pocketd did not stop; killing it" >&2
      kill -KILL "$server_pid"
    fi
  fi
  if [[ -n "${server_pid:-}" ]]; then
    server_status=0
    wait "$server_pid" 2>/dev/null || server_status=$?
    server_pid=
  fi
}
trap 'stop_server; rm -f "$port_file"' EXIT

# The port file appears once pocketd serves (at most 20 s).
for _ in $(seq 1 200); do
  [[ -s "$port_file" ]] && break
  kill -0 "$server_pid" 2>/dev/null || { cat "$log" >&2; exit 1; }
  sleep 0.1
done
[[ -s "$port_file" ]] || { echo "demo.sh: pocketd did not start" >&2; cat "$log" >&2; exit 1; }
address="127.0.0.1:$(cat "$port_file")"
"$build/client/pocket" health --server "$address" --timeout 10 >/dev/null
"$build/client/pocket" info --server "$address"

"$build/client/pocket" generate --input examples/bracket.dxf --server "$address" \
  --tool-radius 3 --stepover 4.5 \
  --output "$out/toolpath.jsonl" --svg "$out/toolpath.svg" --gcode "$out/toolpath.nc" \
  --depth 2 --step-down 1 --feed 800 --plunge-feed 200 --safe-z 5 "$@"

if command -v rsvg-convert >/dev/null; then
  rsvg-convert -o "$out/toolpath.png" "$out/toolpath.svg"
fi

trap - EXIT
stop_server
rm -f "$port_file"
echo "demo.sh: pocketd stopped with exit status $server_status (log: $log)"
echo "demo.sh: the toolpath is in"
echo "  $out/toolpath.svg    (picture: open it in a browser; toolpath.png is it rendered)"
echo "  $out/toolpath.nc     (G-code, grbl)"
echo "  $out/toolpath.jsonl  (every streamed event, one JSON object per line)"
exit "$server_status"
