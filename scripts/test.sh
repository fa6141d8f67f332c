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

# ---- Stage: ASan+UBSan. The core, server and client unit tests, the
# service tests (tests/server, tests/reliability) and the fuzz regression
# files, with every report fatal (-fno-sanitize-recover=all).
start=$SECONDS
asan="$root/build/asan"
echo "test.sh: ASan+UBSan stage: $asan"
cmake -S "$root" -B "$asan" "${san_cmake[@]}" -DPOCKETING_SANITIZE=address,undefined
asan_tests=(geometry_test pocket_test initialization_test fast_marcher_test contour_test
  toolpath_test exact_offset_test coverage_test machining_test
  convert_test validation_test job_runner_test worker_pool_test pocketd_flags_test
  pocketing_service_test pocketd_process_test
  curves_test loop_assembly_test json_input_test dxf_input_test svg_input_test svg_output_test
  gcode_output_test jsonl_output_test examples_test pocket_cli_test pocketing_client_test
  bad_input_test bad_drawing_test fault_test request_fuzz_replay dxf_fuzz_replay svg_fuzz_replay
  token_fuzz_replay client_auth_test
  pocket)  # pocket: tests/drawings' drawing_corpus_test (label client) runs it
ninja -C "$asan" -j "$jobs" "${asan_tests[@]}"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1 \
  LSAN_OPTIONS="suppressions=$root/tests/sanitizers/lsan.supp" \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$asan" --output-on-failure -j "$jobs" --timeout 600 \
    -L '^(core|server|client|reliability|fuzz)$'
stage_took ASan+UBSan "$start"
# ---- End of the ASan+UBSan stage.

# ---- Stage: TSan. The service tests (tests/server: the queue, the reactor,
# cancellation, drain; tests/reliability's fault tests; the worker pool), the
# toolpath tests of a job's second thread (core/internal/level_thread.h:
# levels built while the march goes on), the march-memory store shared by
# two threads (RetainMarchMemory) and the canary that proves races in
# our code still show under
# tests/sanitizers/tsan.supp (which hides only races inside Debian's
# uninstrumented gRPC, protobuf and abseil). Left out: three tests whose
# assertions are wall-clock budgets for an uninstrumented solver (TSan slows
# the march 5-15x), and sigterm_load_test (a loaded pocketd's drain against
# wall-clock bounds); all of them run in the normal and ASan builds.
start=$SECONDS
tsan="$root/build/tsan"
echo "test.sh: TSan stage: $tsan"
cmake -S "$root" -B "$tsan" "${san_cmake[@]}" -DPOCKETING_SANITIZE=thread
ninja -C "$tsan" -j "$jobs" job_runner_test worker_pool_test pocketing_service_test \
  pocketd_process_test fault_test tsan_canary toolpath_test fast_marcher_test
TSAN_OPTIONS="suppressions=$root/tests/sanitizers/tsan.supp second_deadlock_stack=1" \
  ctest --test-dir "$tsan" --output-on-failure -j "$jobs" --timeout 600 \
    -L '^(server|reliability|sanitizer)$' \
    -E 'DeadlinePassingDuringValidationRunsNothing|DeadlinePassingInTheQueueFreesTheSlot|DeadlinePassingWhileMarchingStopsTheWorkerSoon|sigterm_load_test'
TSAN_OPTIONS="suppressions=$root/tests/sanitizers/tsan.supp second_deadlock_stack=1" \
  ctest --test-dir "$tsan" --output-on-failure -j "$jobs" --timeout 600 -L '^core$' \
    -R 'LevelThread|RetainedMemoryIsSharedBetweenThreads'
stage_took TSan "$start"
# ---- End of the TSan stage.

# ---- Stage: fuzzing. tests/fuzz/request_fuzzer (libFuzzer, ASan, UBSan)
# for 60 s from the committed seed corpus, then the drawing readers'
# dxf_fuzzer and svg_fuzzer for 45 s each from corpus_dxf/ and corpus_svg/;
# any crash, leak, timeout (10 s per input) or memory blow-up (2 GiB) fails
# the stage and leaves the input in build/fuzz/artifacts*/: copy it into
# tests/fuzz/regressions*/ and fix it.
start=$SECONDS
fuzz="$root/build/fuzz"
echo "test.sh: fuzz stage: $fuzz"
cmake -S "$root" -B "$fuzz" "${san_cmake[@]}" -DPOCKETING_FUZZ=ON -DPOCKETING_BUILD_TESTS=OFF
ninja -C "$fuzz" -j "$jobs" request_fuzzer dxf_fuzzer svg_fuzzer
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
stage_took fuzz "$start"
# ---- End of the fuzzing stage.

echo "test.sh: all tests passed"
