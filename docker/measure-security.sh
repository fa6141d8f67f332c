#!/usr/bin/env bash
# measure-security.sh: what TLS, tokens and metrics cost a pocketd client (the
# figures of docs/deployment.md). Starts pocketd twice on free loopback ports
# (--workers=2): plaintext, then TLS with a token file and --metrics-listen
# (certificates by docker/make-dev-certs.sh in a temporary directory). For
# each it times RUNS runs of `pocket generate` on INPUT and of `pocket
# health` (a fresh process each, as an exec probe is: start, connect, TLS
# handshake, call) and prints the median and the slowest wall time; against
# the TLS server it also prints the bytes one job streamed
# (pocketing_streamed_bytes_total) and the size of one /metrics answer.
# Usage: docker/measure-security.sh BUILD_DIR [INPUT] [RUNS]
#   BUILD_DIR  holds server/pocketd and client/pocket
#   INPUT      default examples/fig10_two_islands.json; RUNS default 20
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:?usage: measure-security.sh BUILD_DIR [INPUT] [RUNS]}
input=${2:-examples/fig10_two_islands.json}
runs=${3:-20}
pocketd=$build/server/pocketd
pocket=$build/client/pocket

work=$(mktemp -d "${TMPDIR:-/tmp}/pocketing-sec.XXXXXX")
server_pid=
cleanup() {
  if [[ -n "$server_pid" ]]; then kill -KILL "$server_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
/bin/sh docker/make-dev-certs.sh "$work/certs" >/dev/null

# start FLAGS...: pocketd on a free port; sets server_pid and port.
start() {
  rm -f "$work/port"
  "$pocketd" --listen=127.0.0.1:0 --port-file="$work/port" --workers=2 "$@" 2>"$work/log" &
  server_pid=$!
  for _ in $(seq 1 200); do
    [[ -s "$work/port" ]] && break
    kill -0 "$server_pid" 2>/dev/null || { cat "$work/log" >&2; exit 1; }
    sleep 0.1
  done
  port=$(cat "$work/port")
}
stop() {
  kill -TERM "$server_pid"
  wait "$server_pid" || true
  server_pid=
}
# timing NAME CMD...: RUNS runs of CMD; prints the median and the maximum.
timing() {
  local name=$1
  shift
  local times=()
  for _ in $(seq 1 "$runs"); do
    local t0 t1
    t0=$(date +%s.%N)
    "$@" >/dev/null 2>"$work/run.err" ||
      { cat "$work/run.err" >&2; tail -n 5 "$work/log" >&2; echo "measure-security.sh: $name failed: $*" >&2; exit 1; }
    t1=$(date +%s.%N)
    times+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')")
  done
  printf '%s\n' "${times[@]}" | sort -n | awk -v name="$name" '
    { t[NR] = $1 } END { printf "%-28s median %.3f s  max %.3f s  (%d runs)\n", name, t[int((NR + 1) / 2)], t[NR], NR }'
}

start
timing "plaintext generate" "$pocket" generate --server "127.0.0.1:$port" --input "$input" --output "$work/o.jsonl"
timing "plaintext health" "$pocket" health --server "127.0.0.1:$port"
stop

start --tls-cert="$work/certs/server.pem" --tls-key="$work/certs/server.key" \
  --auth-tokens="$work/certs/tokens" --metrics-listen=127.0.0.1:0
metrics=$(grep -o 'metrics on http://127.0.0.1:[0-9]*' "$work/log" | grep -o '[0-9]*$')
tls=(--server "127.0.0.1:$port" --tls-ca "$work/certs/ca.pem")
"$pocket" generate "${tls[@]}" --token-file "$work/certs/client.token" --input "$input" --output "$work/o.jsonl"
bytes=$(/usr/bin/python3 -c '
import sys, urllib.request
text = urllib.request.urlopen(sys.argv[1], timeout=10).read().decode()
print(next(l.split()[1] for l in text.splitlines() if l.startswith("pocketing_streamed_bytes_total ")), len(text))
' "http://127.0.0.1:$metrics/metrics")
echo "one job of $input streamed ${bytes% *} bytes; one /metrics answer is ${bytes#* } bytes"
timing "TLS + token generate" "$pocket" generate "${tls[@]}" --token-file "$work/certs/client.token" \
  --input "$input" --output "$work/o.jsonl"
timing "TLS health" "$pocket" health "${tls[@]}"
stop
