#!/usr/bin/env bash
# test-image.sh: builds the pocketd image from docker/Dockerfile on a local
# Debian base and tests the image itself. No container engine is needed: the
# image is mounted (podman image mount) and its pocketd is run by chroot.
#
#  1. base: a minimal bookworm root made by `debootstrap --variant=minbase`
#     from the same Debian mirror as this host's apt sources, with those
#     sources (bookworm, -updates, -security), upgraded, apt lists removed.
#     Kept as rootfs.tar in $POCKETING_IMAGE_CACHE/bookworm-minbase (default
#     ${XDG_CACHE_HOME:-$HOME/.cache}/pocketing/bookworm-minbase) and rebuilt
#     when missing or older than POCKETING_BASE_MAX_AGE_DAYS (default 30).
#     Imported into podman as localhost/pocketing-base:minbase-<tar digest>
#     (once per tarball).
#  2. image: `podman build --isolation=chroot --format docker --build-arg
#     BASE=<that base>` from the repository root, tagged
#     localhost/pocketing/pocketd:test. The compile cache (ccache) lives in
#     $POCKETING_IMAGE_CACHE/ccache, mounted at /ccache during the build.
#  3. checks on the image: its config (non-root numeric user, EXPOSE 50051,
#     the ENTRYPOINT, a HEALTHCHECK running `pocket health`), its size (at
#     most MAX_IMAGE_MB), no compiler inside (no gcc/g++/cc/c++/clang/cpp
#     binaries, no compiler or -dev package installed), every shared library
#     of both binaries resolved inside the image.
#  4. the image's server: its ENTRYPOINT, exactly as the image states it
#     (pocketd --listen 0.0.0.0:50051), run by chroot as the image's user in a
#     private network namespace (its own loopback, so port 50051 is free and
#     nothing outside can reach it). From the host, in that namespace:
#     the image's HEALTHCHECK command (the image's own pocket) must pass; the
#     host's `pocket health` and `pocket info` must succeed; the host's
#     `pocket generate` on examples/bracket.dxf (lines, arcs, bulges, a spline)
#     must give the same output as the host build running the same job
#     embedded. "The same": the JSON lines are equal as JSON values (numbers
#     exactly) once every "jobId" and the summary's "...Seconds" timings are
#     removed. Then SIGTERM: pocketd must drain and exit 0.
#  5. the image's server with TLS, a token and metrics: certificates and a
#     token file made now with openssl (docker/make-dev-certs.sh, given to the
#     image's user) and bind-mounted at /tmp in the server's own mount
#     namespace; the ENTRYPOINT plus --tls-cert, --tls-key, --auth-tokens and
#     --metrics-listen. The host's `pocket generate --server 127.0.0.1:50051
#     --tls-ca ca.pem --token-file client.token` must give the host build's
#     output again; without the token pocket must exit 1 with
#     UNAUTHENTICATED, and in plaintext it must fail; /metrics (scraped in
#     that network) must count the job and the refusal. Then SIGTERM, exit 0.
#
# Usage: docker/test-image.sh --pocket PATH_TO_HOST_POCKET
# Environment:
#   POCKETING_IMAGE_CACHE        where the base and the compile cache are kept
#   POCKETING_REQUIRE_IMAGE_TEST=1  a skip (no podman, no debootstrap, not
#                                root) is a failure instead
#   POCKETING_IMAGE_JOBS         compile jobs in the image build (default 2)
#   POCKETING_DEBIAN_MIRROR      override the mirror read from apt's sources
# Exit status: 0 passed or skipped (the skip is announced on stderr), 1 failed.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

# MAX_IMAGE_MB: the bound on the runtime image's size (podman's uncompressed
# size). Measured 151 MB on the minbase base (78 MB base, 70 MB runtime
# libraries, 2.4 MB binaries; docs excluded); the headroom is for Debian
# point releases.
readonly MAX_IMAGE_MB=180
readonly IMAGE=localhost/pocketing/pocketd:test
readonly EXAMPLE=examples/bracket.dxf
readonly EXAMPLE_ARGS=(--tool-radius 3 --stepover 4)

host_pocket=
while [[ $# -gt 0 ]]; do
  case "$1" in
    --pocket) host_pocket=$2; shift 2 ;;
    --pocket=*) host_pocket=${1#--pocket=}; shift ;;
    *) echo "usage: test-image.sh --pocket PATH_TO_HOST_POCKET" >&2; exit 2 ;;
  esac
done
[[ -x "$host_pocket" ]] || { echo "test-image.sh: --pocket must name the host's pocket binary" >&2; exit 2; }
host_pocket=$(realpath "$host_pocket")

log() { echo "test-image.sh: $*"; }
fail() { echo "test-image.sh: FAILED: $*" >&2; exit 1; }
skip() {
  {
    echo "################################################################"
    echo "# test-image.sh: SKIPPED: the container image was NOT tested."
    echo "# Reason: $*"
    echo "################################################################"
  } >&2
  [[ "${POCKETING_REQUIRE_IMAGE_TEST:-0}" == 1 ]] && exit 1
  exit 0
}

# ---- can it run here?
[[ "$(id -u)" == 0 ]] || skip "not root (debootstrap and chroot need root)"
for tool in podman debootstrap chroot unshare nsenter ip tar mount openssl; do
  command -v "$tool" >/dev/null || skip "$tool is not installed (scripts/install-deps.sh installs it)"
done
podman info >/dev/null 2>&1 || skip "podman is installed but does not work here: $(podman info 2>&1 | tail -n1)"
unshare --net true 2>/dev/null || skip "unshare --net is not permitted here"
unshare --net --mount true 2>/dev/null || skip "unshare --mount is not permitted here"

start_all=$SECONDS
timings=()
timed() {  # timed NAME START
  timings+=("$1 $((SECONDS - $2))s")
}

cache=${POCKETING_IMAGE_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/pocketing}
base_dir=$cache/bookworm-minbase
mkdir -p "$cache/ccache"

work=$(mktemp -d "${TMPDIR:-/tmp}/pocketing-image-test.XXXXXX")
mounted=
server_pid=
cleanup() {
  if [[ -n "$server_pid" ]] && kill -0 "$server_pid" 2>/dev/null; then
    kill -KILL "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  if [[ -n "$mounted" ]]; then podman image unmount "$IMAGE" >/dev/null 2>&1 || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

# ---- 1. the base.
# mirror_from_sources SUITE_REGEX: the first URI apt uses here for a suite.
mirror_from_sources() {
  local pattern=$1
  {
    # deb822 .sources stanzas.
    for f in /etc/apt/sources.list.d/*.sources; do
      [[ -r "$f" ]] || continue
      awk -v pat="$pattern" '
        /^[ \t]*$/ { if (uri != "" && suites ~ pat) print uri; uri = ""; suites = ""; next }
        /^URIs:/ { uri = $2 }
        /^Suites:/ { suites = $0 }
        END { if (uri != "" && suites ~ pat) print uri }' "$f"
    done
    # One-line sources.
    for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
      [[ -r "$f" ]] || continue
      awk -v pat="$pattern" '$1 == "deb" && $3 ~ pat { print ($2 ~ /^\[/ ? $3 : $2) }' "$f"
    done
  } | awk '/^https?:\/\// && !found { print; found = 1 }'
}
mirror=${POCKETING_DEBIAN_MIRROR:-$(mirror_from_sources '(^| )bookworm( |$)')}
mirror=${mirror:-http://deb.debian.org/debian}
security=$(mirror_from_sources 'bookworm-security')
security=${security:-${mirror%/debian}/debian-security}

max_age_days=${POCKETING_BASE_MAX_AGE_DAYS:-30}
if [[ -f "$base_dir/rootfs.tar" && -f "$base_dir/stamp" ]] &&
  [[ -z "$(find "$base_dir/stamp" -mtime "+$max_age_days")" ]]; then
  log "base: cached in $base_dir ($(head -n1 "$base_dir/stamp"))"
else
  t=$SECONDS
  log "base: debootstrap --variant=minbase bookworm from $mirror into $base_dir (a few minutes)"
  rm -rf "$base_dir.new"
  mkdir -p "$base_dir.new"
  rootfs=$base_dir.new/rootfs
  debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >"$base_dir.new/debootstrap.log" 2>&1 ||
    { tail -n 20 "$base_dir.new/debootstrap.log" >&2; fail "debootstrap failed"; }
  rm -f "$rootfs/etc/apt/sources.list"
  cat >"$rootfs/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $mirror
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: $security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  # Like the official slim images: no docs, man pages or translations.
  printf '%s\n' 'path-exclude /usr/share/doc/*' 'path-include /usr/share/doc/*/copyright' \
    'path-exclude /usr/share/man/*' 'path-exclude /usr/share/info/*' \
    'path-exclude /usr/share/locale/*' 'path-include /usr/share/locale/locale.alias' \
    >"$rootfs/etc/dpkg/dpkg.cfg.d/excludes"
  chroot "$rootfs" /bin/sh -c 'export DEBIAN_FRONTEND=noninteractive &&
    apt-get update -q && apt-get -y -q upgrade && apt-get clean' >>"$base_dir.new/debootstrap.log" 2>&1 ||
    { tail -n 20 "$base_dir.new/debootstrap.log" >&2; fail "upgrading the base failed"; }
  find "$rootfs/usr/share/doc" -mindepth 1 -not -name copyright -not -type d -delete
  find "$rootfs/usr/share/doc" -mindepth 1 -type d -empty -delete
  rm -rf "$rootfs"/usr/share/man/* "$rootfs"/usr/share/info/* "$rootfs"/var/lib/apt/lists/* \
    "$rootfs"/var/cache/apt/* "$rootfs"/var/log/apt "$rootfs"/var/log/dpkg.log "$rootfs"/tmp/*
  find "$rootfs/usr/share/locale" -mindepth 1 -maxdepth 1 -not -name locale.alias -exec rm -rf {} +
  tar --numeric-owner -C "$rootfs" -cf "$base_dir.new/rootfs.tar" .
  rm -rf "$rootfs"
  echo "bookworm minbase from $mirror, security $security, made $(date -u +%FT%TZ)" \
    >"$base_dir.new/stamp"
  rm -rf "$base_dir"
  mv "$base_dir.new" "$base_dir"
  timed "debootstrap" "$t"
fi
digest=$(sha256sum "$base_dir/rootfs.tar" | cut -c1-16)
base=localhost/pocketing-base:minbase-$digest
if ! podman image exists "$base"; then
  t=$SECONDS
  log "base: importing $base"
  podman import --quiet "$base_dir/rootfs.tar" "$base" >/dev/null
  timed "import" "$t"
fi

# ---- 2. the image.
t=$SECONDS
previous_id=$(podman image inspect --format '{{.Id}}' "$IMAGE" 2>/dev/null || true)
log "image: podman build --isolation=chroot --build-arg BASE=$base (build log: $work/build.log)"
if ! podman build --isolation=chroot --format docker --layers \
  --build-arg BASE="$base" --build-arg JOBS="${POCKETING_IMAGE_JOBS:-2}" \
  -v "$cache/ccache:/ccache" -f docker/Dockerfile -t "$IMAGE" "$root" >"$work/build.log" 2>&1; then
  tail -n 40 "$work/build.log" >&2
  fail "podman build failed"
fi
timed "build" "$t"
t=$SECONDS
# The previous run's image goes (the cached build layers stay for the next run).
if [[ -n "$previous_id" && "$previous_id" != "$(podman image inspect --format '{{.Id}}' "$IMAGE")" ]]; then
  podman rmi "$previous_id" >/dev/null 2>&1 || true
fi

# ---- 3. the image's config, size and contents.
inspect() { podman image inspect --format "$1" "$IMAGE"; }
user=$(inspect '{{.Config.User}}')
entrypoint_json=$(inspect '{{json .Config.Entrypoint}}')
healthcheck_json=$(inspect '{{json .Config.Healthcheck}}')
exposed=$(inspect '{{json .Config.ExposedPorts}}')
env_json=$(inspect '{{json .Config.Env}}')
size=$(inspect '{{.Size}}')

[[ "$user" =~ ^[0-9]+(:[0-9]+)?$ ]] || fail "the image's USER '$user' is not numeric uid[:gid]"
[[ "${user%%:*}" != 0 ]] || fail "the image runs as root"
[[ "$exposed" == *'"50051/tcp"'* ]] || fail "the image does not EXPOSE 50051: $exposed"
[[ "$entrypoint_json" == '["pocketd","--listen","0.0.0.0:50051"]' ]] ||
  fail "unexpected ENTRYPOINT $entrypoint_json"
size_mb=$((size / 1000000))
log "image: $IMAGE is $size_mb MB (bound $MAX_IMAGE_MB MB), user $user"
((size_mb <= MAX_IMAGE_MB)) || fail "the image is $size_mb MB, more than $MAX_IMAGE_MB MB"

# json_list JSON: one element a line (the configs are JSON arrays of strings).
json_list() { /usr/bin/python3 -c 'import json,sys; [print(x) for x in (json.loads(sys.argv[1]) or [])]' "$1"; }
mapfile -t entrypoint < <(json_list "$entrypoint_json")
mapfile -t env < <(json_list "$env_json")
mapfile -t healthcheck < <(/usr/bin/python3 -c '
import json, sys
h = json.loads(sys.argv[1]) or {}
test = h.get("Test") or []
if test[:1] == ["CMD"]:
    print("\n".join(test[1:]))
' "$healthcheck_json")
[[ "${healthcheck[0]:-}" == pocket && "${healthcheck[1]:-}" == health ]] ||
  fail "the image's HEALTHCHECK is not ['CMD', 'pocket', 'health', ...]: $healthcheck_json"

mnt=$(podman image mount "$IMAGE")
mounted=1
[[ -x "$mnt/usr/local/bin/pocketd" && -x "$mnt/usr/local/bin/pocket" ]] ||
  fail "the image lacks /usr/local/bin/pocketd or pocket"

# Executables only, in the directories a toolchain installs them to (a name
# match anywhere would hit dpkg's gcc-12-base lists: that package is the
# runtime's, libgcc-s1 depends on it).
compilers=$(find "$mnt/usr/bin" "$mnt/usr/sbin" "$mnt/usr/local/bin" "$mnt/usr/libexec" \
  "$mnt/usr/lib/gcc" "$mnt/bin" "$mnt/sbin" -xdev \( -type f -o -type l \) \
  \( -name gcc -o -regex '.*/gcc-[0-9]+' -o -name g++ -o -regex '.*/g\+\+-[0-9]+' -o -name cc \
  -o -name c++ -o -name cpp -o -regex '.*/cpp-[0-9]+' -o -name 'clang*' -o -name '*-linux-gnu-gcc*' \
  -o -name '*-linux-gnu-g++*' -o -name cc1 -o -name cc1plus -o -name ld -o -name as \) \
  -print 2>/dev/null || true)
[[ -z "$compilers" ]] || fail "the runtime image holds compiler binaries: $compilers"
bad_packages=$(chroot "$mnt" dpkg-query -W -f='${Package}\n' |
  grep -E '^(gcc(-[0-9]+)?|g\+\+(-[0-9]+)?|cpp(-[0-9]+)?|clang.*|llvm.*|binutils.*|build-essential|libc6-dev|libstdc\+\+-[0-9]+-dev)$' ||
  true)
[[ -z "$bad_packages" ]] || fail "the runtime image has toolchain packages installed: $bad_packages"
dev_packages=$(chroot "$mnt" dpkg-query -W -f='${Package}\n' | grep -E -- '-dev$' || true)
[[ -z "$dev_packages" ]] || fail "the runtime image has -dev packages installed: $dev_packages"
for binary in pocketd pocket; do
  if chroot "$mnt" ldd "/usr/local/bin/$binary" | grep -q 'not found'; then
    chroot "$mnt" ldd "/usr/local/bin/$binary" | grep 'not found' >&2
    fail "$binary has unresolved libraries in the image"
  fi
done
log "image: no compiler, no -dev package, all libraries resolved"
timed "image checks" "$t"

# ---- 4. the image's server.
t=$SECONDS
# in_image_net CMD...: CMD in the server's network namespace.
in_image_net() { nsenter --net="/proc/$server_pid/ns/net" -- "$@"; }
# in_image CMD...: CMD inside the image, as its user, in the server's network.
in_image() { in_image_net env -i "${env[@]}" chroot --userspec="$user" "$mnt" "$@"; }

server_log=$work/pocketd.log
# The ENTRYPOINT verbatim, plus one argument as `docker run` would append,
# with the image's environment, as the image's user, chrooted into the image,
# in a new network namespace whose loopback the start script brings up. The
# process keeps its pid through the execs, so $server_pid is pocketd.
start_script='ip link set lo up || exit 97
user=$1 mnt=$2 nenv=$3
shift 3
exec env -i "${@:1:nenv}" chroot --userspec="$user" "$mnt" "${@:nenv+1}"'
unshare --net -- /bin/bash -c "$start_script" _ "$user" "$mnt" "${#env[@]}" "${env[@]}" \
  "${entrypoint[@]}" --workers=2 2>"$server_log" &
server_pid=$!

# Serving within 20 s (bounded poll), or the server died.
address=127.0.0.1:50051
serving=0
for _ in $(seq 1 100); do
  kill -0 "$server_pid" 2>/dev/null || { cat "$server_log" >&2; fail "the image's pocketd exited at start"; }
  if [[ -e "/proc/$server_pid/ns/net" ]] &&
    in_image_net "$host_pocket" health --server "$address" --timeout 1 >/dev/null 2>&1; then
    serving=1
    break
  fi
  sleep 0.2
done
((serving)) || { cat "$server_log" >&2; fail "the image's pocketd did not become SERVING in 20 s"; }
[[ "$(readlink "/proc/$server_pid/root")" == "$mnt" ]] || fail "pocketd does not run inside the image root"
server_uid=$(awk '/^Uid:/ {print $2}' "/proc/$server_pid/status")
[[ "$server_uid" == "${user%%:*}" ]] || fail "pocketd runs as uid $server_uid, not the image's ${user%%:*}"
log "server: the image's pocketd serves on $address (private loopback) as uid $server_uid"

in_image "${healthcheck[@]}" >/dev/null || fail "the image's HEALTHCHECK command failed against its own server"
log "server: the image's HEALTHCHECK (${healthcheck[*]}) passes"
in_image_net "$host_pocket" health --server "$address" --service pocketing.v1.PocketingService \
  >/dev/null || fail "host pocket health (pocketing.v1.PocketingService) failed"
in_image_net "$host_pocket" info --server "$address" >"$work/info.txt" ||
  fail "host pocket info failed"
log "server: host pocket health and info pass"

in_image_net "$host_pocket" generate --server "$address" --input "$EXAMPLE" "${EXAMPLE_ARGS[@]}" \
  --output "$work/image.jsonl" >/dev/null 2>"$work/generate-image.log" ||
  { cat "$work/generate-image.log" >&2; fail "the job against the image's pocketd failed"; }
"$host_pocket" generate --input "$EXAMPLE" "${EXAMPLE_ARGS[@]}" --output "$work/host.jsonl" \
  >/dev/null 2>"$work/generate-host.log" ||
  { cat "$work/generate-host.log" >&2; fail "the host's embedded job failed"; }
# same_output IMAGE_JSONL HOST_JSONL: the two job outputs are equal (see 4.).
same_output() {
  /usr/bin/python3 - "$1" "$2" <<'EOF'
import json, sys

def normalized(path):
    """The job's responses without job ids and the summary's timings."""
    out = []
    with open(path) as f:
        for line in f:
            if not line.strip():
                continue
            response = json.loads(line)
            for body in response.values():
                if isinstance(body, dict):
                    body.pop("jobId", None)
            summary = response.get("summary")
            if summary is not None:
                for key in [k for k in summary if k.endswith("Seconds")]:
                    del summary[key]
            out.append(response)
    return out

image, host = normalized(sys.argv[1]), normalized(sys.argv[2])
levels = sum(1 for r in image if "level" in r)
if levels == 0 or not any("summary" in r for r in image):
    sys.exit(f"the image's stream has {levels} levels and no summary")
if image != host:
    for i, (a, b) in enumerate(zip(image, host)):
        if a != b:
            sys.exit(f"response {i} differs: image {json.dumps(a)[:300]} host {json.dumps(b)[:300]}")
    sys.exit(f"{len(image)} responses from the image, {len(host)} from the host")
print(f"test-image.sh: job: {len(image)} responses ({levels} levels) equal to the host build's")
EOF
}
same_output "$work/image.jsonl" "$work/host.jsonl" || fail "the image's output differs from the host build's"

# stop_server: SIGTERM; pocketd must drain and exit 0.
stop_server() {
  kill -TERM "$server_pid"
  local status=0
  # Bounded: nothing runs, so the drain is quick; 60 s is far beyond --grace=30.
  for _ in $(seq 1 600); do
    kill -0 "$server_pid" 2>/dev/null || break
    sleep 0.1
  done
  kill -0 "$server_pid" 2>/dev/null && { cat "$server_log" >&2; fail "pocketd did not exit within 60 s of SIGTERM"; }
  wait "$server_pid" || status=$?
  server_pid=
  ((status == 0)) || { cat "$server_log" >&2; fail "pocketd exited $status after SIGTERM, not 0"; }
  grep -q "draining" "$server_log" || fail "pocketd's log does not show the drain"
  log "server: SIGTERM: drained and exited 0"
}
stop_server
timed "server test" "$t"

# ---- 5. the image's server with TLS, a token and metrics.
t=$SECONDS
[[ -d "$mnt/tmp" ]] || fail "the image has no /tmp to mount the certificates on"
files=$work/tls
/bin/sh docker/make-dev-certs.sh "$files" "$user" >/dev/null || fail "docker/make-dev-certs.sh failed"
server_log=$work/pocketd-tls.log
# As in 4., and in a mount namespace of its own, where $files is bound at the
# image's /tmp (the image mount itself is read-only).
tls_start_script='ip link set lo up || exit 97
user=$1 mnt=$2 files=$3 nenv=$4
shift 4
mount --bind "$files" "$mnt/tmp" || exit 98
exec env -i "${@:1:nenv}" chroot --userspec="$user" "$mnt" "${@:nenv+1}"'
unshare --net --mount -- /bin/bash -c "$tls_start_script" _ "$user" "$mnt" "$files" "${#env[@]}" \
  "${env[@]}" "${entrypoint[@]}" --workers=2 --tls-cert=/tmp/server.pem --tls-key=/tmp/server.key \
  --auth-tokens=/tmp/tokens --metrics-listen=127.0.0.1:9090 --log-format=json 2>"$server_log" &
server_pid=$!
tls=(--server "$address" --tls-ca "$files/ca.pem")
serving=0
for _ in $(seq 1 100); do
  kill -0 "$server_pid" 2>/dev/null || { cat "$server_log" >&2; fail "the image's pocketd with TLS exited at start"; }
  if [[ -e "/proc/$server_pid/ns/net" ]] &&
    in_image_net "$host_pocket" health "${tls[@]}" --timeout 1 >/dev/null 2>&1; then
    serving=1
    break
  fi
  sleep 0.2
done
((serving)) || { cat "$server_log" >&2; fail "the image's pocketd with TLS did not become SERVING in 20 s"; }
log "server: the image's pocketd serves TLS with tokens on $address"

in_image_net "$host_pocket" generate "${tls[@]}" --token-file "$files/client.token" --input "$EXAMPLE" \
  "${EXAMPLE_ARGS[@]}" --output "$work/tls.jsonl" >/dev/null 2>"$work/generate-tls.log" ||
  { cat "$work/generate-tls.log" "$server_log" >&2; fail "pocket generate --tls-ca --token-file failed"; }
same_output "$work/tls.jsonl" "$work/host.jsonl" || fail "the image's output over TLS differs from the host build's"
refused=0
in_image_net "$host_pocket" info "${tls[@]}" --retries 0 >/dev/null 2>"$work/no-token.log" || refused=$?
if ((refused != 1)) || ! grep -q UNAUTHENTICATED "$work/no-token.log"; then
  cat "$work/no-token.log" >&2
  fail "a call without the token was not refused with UNAUTHENTICATED (exit $refused)"
fi
if in_image_net "$host_pocket" info --server "$address" --token-file "$files/client.token" --retries 0 \
  >/dev/null 2>&1; then
  fail "the TLS server answered a plaintext call"
fi
log "server: TLS job with the token passes; no token: UNAUTHENTICATED; plaintext: refused"
in_image_net /usr/bin/python3 - <<'EOF' || fail "the image's metrics do not count the job and the refusal"
import urllib.request
with urllib.request.urlopen("http://127.0.0.1:9090/metrics", timeout=10) as r:
    text = r.read().decode()
samples = dict(line.rsplit(" ", 1) for line in text.splitlines() if line and not line.startswith("#"))
want = {'pocketing_jobs_total{outcome="completed"}': "1",
        'pocketing_client_jobs_total{client="example",outcome="completed"}': "1",
        'pocketing_refusals_total{reason="unauthenticated"}': "1"}
for key, value in want.items():
    if samples.get(key) != value:
        raise SystemExit(f"{key} = {samples.get(key)}, want {value}")
if float(samples["pocketing_streamed_bytes_total"]) <= 0:
    raise SystemExit("no bytes streamed")
print("test-image.sh: metrics: the job, the refusal and the bytes streamed are counted")
EOF
if grep -qF "$(tail -n1 "$files/client.token")" "$server_log"; then fail "pocketd's log holds the token"; fi
stop_server
timed "TLS server test" "$t"

log "PASSED in $((SECONDS - start_all))s (${timings[*]})"
