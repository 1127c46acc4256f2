#!/usr/bin/env bash
# Runs the whole test suite: builds build/ if needed and runs ctest there. With --sanitize it also
# builds build-asan/ with AddressSanitizer + UndefinedBehaviorSanitizer and runs the suite again,
# and build-tsan/ with ThreadSanitizer for the core, storage and daemon suites (orthonetd itself
# instrumented; the daemon suites of build/ drive it).
#
#   tests/run.sh              unit, storage, accuracy, integration, deploy and reflection-client tests
#   tests/run.sh --sanitize   the same, then again under ASan+UBSan, core, storage and the
#                             daemon suites under TSan, valgrind on the unit suites, then a
#                             short libFuzzer run
#   tests/run.sh --package    also builds the Debian packages, lints, installs, runs, purges them
#                             (tests/deploy/package_test.sh: root on a throwaway machine only)
#   CI runs tests/run.sh --sanitize --package.
set -euo pipefail
cd "$(dirname "$0")/.."
sanitize=0
package=0
for arg in "$@"; do
  case "$arg" in
    --sanitize) sanitize=1 ;;
    --package) package=1 ;;
    *) echo "usage: $0 [--sanitize] [--package]" >&2; exit 2 ;;
  esac
done
jobs=$(nproc)
# OpenBLAS (loaded with OpenCV's LAPACK and libtorch) starts a thread in every process that
# spins on sched_yield for its first tenth of a second: in suites that start processes by the
# hundred, CPU taken from the suite beside them. With one thread none is started, and libtorch's
# few matrix products (the classifier head) run on their caller's thread. Measured:
# settings_flags_test.sh under ASan 10.4 -> 8.8 CPU-seconds, the classifier head suite 9.7 ->
# 8.5 at the same wall time.
export OPENBLAS_NUM_THREADS=1
# Each phase's seconds (and, for a build, the tree's compiler-cache hits) go to a table printed
# at the end, failed or not; .ci/run passes its own file with the dependencies' row in it.
phase_log=${ORTHONET_PHASE_LOG:-$(mktemp)}
phase() {
  echo "==> $1 ($(( SECONDS - t0 )) s)"
  printf '%s\t%s\t%s\n' "$1" "$(( SECONDS - t0 ))" "${2:-}" >>"$phase_log"
  t0=$SECONDS
}
print_phases() {
  echo "==> phases (seconds; compiler cache: hits of compiled files)"
  awk -F'\t' '{ printf "  %-52s %6d  %s\n", $1, $2, $3; total += $2 }
    END { printf "  %-52s %6d\n", "total", total }' "$phase_log" || true
  [ -n "${ORTHONET_PHASE_LOG:-}" ] || rm -f "$phase_log"
}
trap print_phases EXIT
# Builds tree $1 (further arguments go to cmake --build), its ccache log started afresh.
build_tree() {
  local dir=$1
  shift
  rm -f "$dir/ccache-stats.log"
  cmake --build "$dir" -j "$jobs" "$@"
}
# "ccache N/M hit" for the last build of tree $1: what ccache logged there (the launcher that
# CMakeLists.txt sets writes ccache-stats.log into each tree).
cache_hits() {
  if ! command -v ccache >/dev/null || [ ! -f "$1/ccache-stats.log" ]; then
    echo "ccache: none"
    return
  fi
  # --show-log-stats reads only that tree's log (--print-stats would print the global counters,
  # which every other build on the machine moves too); its first "Hits:" line is "Hits: H / N".
  CCACHE_STATSLOG=$1/ccache-stats.log ccache --show-log-stats |
    awk '/^ *Hits:/ { printf "ccache %d/%d hit\n", $2, $4; exit }'
}
t0=$SECONDS
# Runs each argument, a command line, $jobs at a time (the suites use free loopback ports and
# their own temporary folders, as under ctest -j). A command's output is kept and printed when it
# fails; the first failure starts no more and returns non-zero.
in_parallel() {
  local what=$1
  shift
  printf '%s\0' "$@" | xargs -0 -P "$jobs" -n 1 bash -c '
    log=$(mktemp)
    if ! eval "$1" >"$log" 2>&1; then
      cat "$log"; rm -f "$log"; echo "FAILED $0: $1"; exit 255
    fi
    summary=$(grep -o "[0-9]* tests\? from .* ran\. .*" "$log" | tail -n 1)
    rm -f "$log"; echo "passed $0: $1 ${summary}"' "$what"
}

# Every tree compiles its sources in unity batches (cmake/orthonet_unity.cmake; the cold and
# warm figures are in docs/results/build.md). ORTHONET_UNITY_BUILD=OFF compiles file by file
# (what an edit-compile loop wants).
unity=-DORTHONET_UNITY_BUILD=${ORTHONET_UNITY_BUILD:-ON}
export ORTHONET_UNITY_BUILD=${ORTHONET_UNITY_BUILD:-ON}  # tests/fuzz/run.sh's tree too
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "$unity" >/dev/null
build_tree build
phase "build" "$(cache_hits build)"
ctest --test-dir build --output-on-failure -j "$jobs"
phase "tests"

if [ "$package" -eq 1 ]; then
  tests/deploy/package_test.sh build "${ORTHONET_SHARED_DIR:-../shared}"
  phase "Debian packages: build, lintian, install, run, purge"
fi

if [ "$sanitize" -eq 1 ]; then
  # -O1, the sanitizers' recommended level (compiles ~30% faster than -O2; the tests' heavy
  # work is in Debian's uninstrumented OpenCV anyway), and without -DNDEBUG: assertions (ours,
  # Eigen's) are checked there too; only our code is instrumented (PCL,
  # OpenCV and gRPC come from Debian as they are). -g1: functions and line numbers, all that a
  # sanitizer's stack trace prints, without the types and variables that make -g slow to compile.
  # The benchmarks are not tests: build/ has them, the sanitizer trees skip them (CI time).
  sanitizer_flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1"
    "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1" -DORTHONET_BUILD_BENCHMARKS=OFF "$unity")
  cmake -S . -B build-asan -G Ninja "${sanitizer_flags[@]}" -DORTHONET_SANITIZE=ON >/dev/null
  build_tree build-asan
  phase "sanitizer build" "$(cache_hits build-asan)"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure -j "$jobs"
  phase "tests under ASan+UBSan"
  # ThreadSanitizer on core (the CNN batching queue with the real network, the threaded scan),
  # storage, and the daemon. build-tsan/ holds what must be instrumented: orthonetd and the two
  # suites whose own threads TSan checks (core, storage). Every daemon suite is the release
  # tree's binary, driving build-tsan's orthonetd ($ORTHONET_TEST_ORTHONETD), so that none of
  # them is compiled a third time: integration, operations (many clients, two daemons on one
  # file, backup under load); sensor input, scenes (a frame's objects in one CNN batch); the
  # classifier head, trained on a thread of the daemon while it serves; fleet (three daemons
  # following one PostgreSQL memory, which is stopped and killed); limits, security, open-ended;
  # stress, overload (64 clients on the real CNN); crash campaign, disk full, the bad-input
  # catalogue. Not the read-only suite: its daemon runs as "nobody", which may not write the
  # reports to build-tsan/ (and it has no concurrency of its own). Debian's
  # OpenCV/TBB/GDAL/OpenNI2 and gRPC/abseil are not instrumented: tests/tsan.supp says what is
  # suppressed and why, and ignore_noninstrumented_modules=1 stops TSan from checking libc calls
  # made from inside those libraries (their own hand-offs are invisible to it). Our code's reads
  # and writes in the daemon, core and storage are checked everywhere.
  # Reports go to build-tsan/tsan-report.PID (the daemons' too: their temp folders are removed
  # by the tests) and are printed when a suite fails.
  export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 ignore_noninstrumented_modules=1 suppressions=$PWD/tests/tsan.supp log_path=$PWD/build-tsan/tsan-report"
  cmake -S . -B build-tsan -G Ninja "${sanitizer_flags[@]}" -DORTHONET_TSAN=ON >/dev/null
  build_tree build-tsan --target orthonetd orthonet_core_tests orthonet_storage_tests
  phase "TSan build (orthonetd, core and storage suites)" "$(cache_hits build-tsan)"
  # Longest first (as each ran under TSan in CI), so that the last two finish together.
  tsan_daemon="ORTHONET_TEST_ORTHONETD=$PWD/build-tsan/server/orthonetd build/tests"
  integration="$tsan_daemon/integration/orthonet_integration_tests --gtest_filter"
  reliability="$tsan_daemon/reliability/orthonet_reliability_tests --gtest_filter"
  tsan_suites=("build-tsan/tests/core/orthonet_core_tests"
    "$integration='DaemonTest.*'"
    "$integration='SensorInputTest.*'"
    "$integration='SceneTest.*'"
    "$integration='FleetTest.*'"
    "$integration='OpenEndedDaemonTest.*'"
    "$reliability='Overload.*'"
    "$reliability='*/CrashCampaign.*'"
    "$tsan_daemon/integration/orthonet_classifier_head_tests"
    "$integration='OperationsTest.*'"
    "build-tsan/tests/storage/orthonet_storage_tests"
    "$integration='SecurityTest.*'"
    "$reliability='Stress.*'"
    "$integration='LimitsTest.*'"
    "$reliability='DiskFull.*'"
    "$reliability='BadInputCatalogue.*'")
  rm -f build-tsan/tsan-report.*
  # A suite fails on its exit status, and the phase also on any report left behind: a daemon
  # that a test kills (SIGKILL) may have stopped on a race the test never noticed.
  if ! in_parallel "under TSan" "${tsan_suites[@]}" || compgen -G 'build-tsan/tsan-report.*' >/dev/null; then
    cat build-tsan/tsan-report.* 2>/dev/null || true
    echo "FAILED under TSan (a report's file name holds its process's PID)"
    exit 1
  fi
  phase "core, storage and daemon tests under TSan"
  # valgrind memcheck on the unit suites (the real-CNN tests take minutes per forward under
  # valgrind, the segmentation of mOSD's 45 frames minutes as well, and libtorch, which trains
  # the offline classifier, is not checked here either: they run under ASan above instead).
  vg="valgrind --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite \
    --show-possibly-lost=no -q"
  # The core suite in two gtest shards (about 67 s of the phase's 89 s under memcheck, so that
  # alone it decided the phase's time), the longest first.
  core_vg="$vg build/tests/core/orthonet_core_tests --gtest_filter='-Cnn*:*RealCnn*'"
  in_parallel "under valgrind memcheck" \
    "GTEST_TOTAL_SHARDS=2 GTEST_SHARD_INDEX=0 $core_vg" \
    "GTEST_TOTAL_SHARDS=2 GTEST_SHARD_INDEX=1 $core_vg" \
    "$vg build/tests/eval/orthonet_eval_tests --gtest_filter='-SceneSegmentationAccuracy.*:ClassifierEvaluation.*'" \
    "$vg build/tests/storage/orthonet_storage_tests" \
    "$vg build/tests/server/orthonet_server_tests" || exit 1
  phase "unit tests under valgrind memcheck"
  # libFuzzer on the decoding/validation/descriptor path, briefly (tests/fuzz/run.sh SECONDS for more).
  tests/fuzz/run.sh "${ORTHONET_FUZZ_SECONDS:-15}"
  phase "fuzzing (build and run)" "$(cache_hits build-fuzz)"
fi
