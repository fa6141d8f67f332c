#!/usr/bin/env bash
# test.sh: installs what the build needs, builds everything and runs every
# test. Exits non-zero on any failure. Usage: scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
jobs=$(nproc)

scripts/install-deps.sh

build="$root/build/test"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPOCKETING_WERROR=ON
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
san_cmake=(-G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DPOCKETING_WERROR=ON
  -DPOCKETING_BUILD_BENCH=OFF)
if command -v ccache >/dev/null; then
  san_cmake+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="$root"
fi
stage_took() { echo "test.sh: $1 stage took $((SECONDS - $2)) s"; }
# build_labels DIR LABEL...: builds tests_<label> for each label (the targets
# every test carrying it needs, tests/CMakeLists.txt), then fails if any test
# of those labels has no executable (a <target>_NOT_BUILT placeholder, or a
# command ctest cannot find: either would be reported as Not Run).
build_labels() {
  local dir=$1
  shift
  local targets=() regex
  for label in "$@"; do targets+=("tests_$label"); done
  regex="^($(IFS='|'; echo "$*"))\$"
  ninja -C "$dir" -j "$jobs" "${targets[@]}"
  local missing
  missing=$(ctest --test-dir "$dir" -N -L "$regex" 2>&1 |
    grep -oE '[A-Za-z0-9_]+_NOT_BUILT|Could not find executable .*' | sort -u || true)
  if [ -n "$missing" ]; then
    echo "test.sh: $dir: tests labelled $* have no executable: $missing" >&2
    exit 1
  fi
}

# ---- Stage: ASan+UBSan. Every test labelled core, server, client,
# reliability or fuzz (unit tests, service tests, the bad-input tables, the
# fuzz regression files), with every report fatal (-fno-sanitize-recover=all).
# The build dir is $POCKETING_ASAN_DIR (default build/asan).
start=$SECONDS
asan="${POCKETING_ASAN_DIR:-$root/build/asan}"
echo "test.sh: ASan+UBSan stage: $asan"
cmake -S "$root" -B "$asan" "${san_cmake[@]}" -DPOCKETING_SANITIZE=address,undefined
build_labels "$asan" core server client reliability fuzz
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1 \
  LSAN_OPTIONS="suppressions=$root/tests/sanitizers/lsan.supp" \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$asan" --output-on-failure -j "$jobs" --timeout 600 \
    -L '^(core|server|client|reliability|fuzz)$'
stage_took ASan+UBSan "$start"
# ---- End of the ASan+UBSan stage.

# ---- Stage: TSan. Every test labelled server or reliability (the queue,
# the reactor, cancellation, drain, the fault tests, the worker pool), the
# core tests labelled threads filtered to those of a job's second thread
# (core/internal/level_thread.h: levels built while the march goes on) and
# of the march-memory store shared by two threads (RetainMarchMemory), and
# the canary (label sanitizer) that proves races in our code still show under
# tests/sanitizers/tsan.supp (which hides only races inside Debian's
# uninstrumented gRPC, protobuf and abseil). Left out: three tests whose
# assertions are wall-clock budgets for an uninstrumented solver (TSan slows
# the march 5-15x), and sigterm_load_test (a loaded pocketd's drain against
# wall-clock bounds); all of them run in the normal and ASan builds.
start=$SECONDS
tsan="${POCKETING_TSAN_DIR:-$root/build/tsan}"
echo "test.sh: TSan stage: $tsan"
cmake -S "$root" -B "$tsan" "${san_cmake[@]}" -DPOCKETING_SANITIZE=thread
build_labels "$tsan" server reliability sanitizer threads
TSAN_OPTIONS="suppressions=$root/tests/sanitizers/tsan.supp second_deadlock_stack=1" \
  ctest --test-dir "$tsan" --output-on-failure -j "$jobs" --timeout 600 \
    -L '^(server|reliability|sanitizer)$' \
    -E 'DeadlinePassingDuringValidationRunsNothing|DeadlinePassingInTheQueueFreesTheSlot|DeadlinePassingWhileMarchingStopsTheWorkerSoon|sigterm_load_test'
TSAN_OPTIONS="suppressions=$root/tests/sanitizers/tsan.supp second_deadlock_stack=1" \
  ctest --test-dir "$tsan" --output-on-failure -j "$jobs" --timeout 600 -L '^threads$' \
    -R 'LevelThread|RetainedMemoryIsSharedBetweenThreads'
stage_took TSan "$start"
# ---- End of the TSan stage.

# ---- Stage: fuzzing. tests/fuzz/request_fuzzer (libFuzzer, ASan, UBSan)
# for 60 s from the committed seed corpus, then the drawing readers'
# dxf_fuzzer and svg_fuzzer for 45 s each from corpus_dxf/ and corpus_svg/,
# then token_fuzzer (the token file and bearer parsers) for 30 s from
# corpus_tokens/; any crash, leak, timeout (10 s per input) or memory blow-up (2 GiB) fails
# the stage and leaves the input in build/fuzz/artifacts*/: copy it into
# tests/fuzz/regressions*/ and fix it.
start=$SECONDS
fuzz="$root/build/fuzz"
echo "test.sh: fuzz stage: $fuzz"
cmake -S "$root" -B "$fuzz" "${san_cmake[@]}" -DPOCKETING_FUZZ=ON -DPOCKETING_BUILD_TESTS=OFF
ninja -C "$fuzz" -j "$jobs" request_fuzzer dxf_fuzzer svg_fuzzer token_fuzzer
mkdir -p "$fuzz/artifacts" "$fuzz/corpus"
"$fuzz/tests/fuzz/request_fuzzer" -max_total_time=60 -timeout=10 -rss_limit_mb=2048 \
  -max_len=65536 -print_final_stats=1 -artifact_prefix="$fuzz/artifacts/" \
  "$fuzz/corpus" "$root/tests/fuzz/corpus"
for reader in dxf svg; do
  mkdir -p "$fuzz/artifacts_$reader" "$fuzz/corpus_$reader"
  "$fuzz/tests/fuzz/${reader}_fuzzer" -max_total_time=45 -timeout=10 -rss_limit_mb=2048 \
    -max_len=65536 -print_final_stats=1 -artifact_prefix="$fuzz/artifacts_$reader/" \
    "$fuzz/corpus_$reader" "$root/tests/fuzz/corpus_$reader"
done
mkdir -p "$fuzz/artifacts_tokens" "$fuzz/corpus_tokens"
"$fuzz/tests/fuzz/token_fuzzer" -max_total_time=30 -timeout=10 -rss_limit_mb=2048 \
  -max_len=65536 -print_final_stats=1 -artifact_prefix="$fuzz/artifacts_tokens/" \
  "$fuzz/corpus_tokens" "$root/tests/fuzz/corpus_tokens"
stage_took fuzz "$start"
# ---- End of the fuzzing stage.

echo "test.sh: all tests passed"
