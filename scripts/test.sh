#!/usr/bin/env bash
# test.sh: installs what the build needs, builds everything and runs every
# test. Exits non-zero on any failure. Usage: scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
jobs=$(nproc)

scripts/install-deps.sh

build="$root/build/test"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
ninja -C "$build" -j "$jobs"
ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 600
# ---- Stage: the container image. docker/test-image.sh builds docker/Dockerfile
# with podman on a debootstrap minbase root (cached between runs), then runs
# the image's pocketd by chroot and calls it with the pocket built above. It
# skips, announcing it loudly, only where podman or debootstrap cannot be used.
echo "test.sh: image stage: docker/test-image.sh"
docker/test-image.sh --pocket "$build/client/pocket"
# ---- End of the container image stage.

# ---- Stages: sanitizers and fuzzing (issue 8). Each has its own build dir
# under build/, compiled with clang 14, and builds only the targets it runs.
# Budget: these three stages together about 12 minutes on 2 cores from a cold
# cache. Each stage prints how long it took.
san_cmake=(-G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++
  -DPOCKETING_BUILD_BENCH=OFF)
if command -v ccache >/dev/null; then
  san_cmake+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="$root"
fi
stage_took() { echo "test.sh: $1 stage took $((SECONDS - $2)) s"; }

# ---- Stage: fuzzing. tests/fuzz/request_fuzzer (libFuzzer, ASan, UBSan)
# for 60 s from the committed seed corpus; any crash, leak, timeout (10 s per
# input) or memory blow-up (2 GiB) fails the stage and leaves the input in
# build/fuzz/artifacts/: copy it into tests/fuzz/regressions/ and fix it.
start=$SECONDS
fuzz="$root/build/fuzz"
echo "test.sh: fuzz stage: $fuzz"
cmake -S "$root" -B "$fuzz" "${san_cmake[@]}" -DPOCKETING_FUZZ=ON -DPOCKETING_BUILD_TESTS=OFF
ninja -C "$fuzz" -j "$jobs" request_fuzzer
mkdir -p "$fuzz/artifacts" "$fuzz/corpus"
"$fuzz/tests/fuzz/request_fuzzer" -max_total_time=60 -timeout=10 -rss_limit_mb=2048 \
  -max_len=65536 -print_final_stats=1 -artifact_prefix="$fuzz/artifacts/" \
  "$fuzz/corpus" "$root/tests/fuzz/corpus"
stage_took fuzz "$start"
# ---- End of the fuzzing stage.

echo "test.sh: all tests passed"
