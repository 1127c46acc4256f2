#!/usr/bin/env bash
# Runs the whole test suite: builds build/ if needed and runs ctest there. With --sanitize it also
# builds build-asan/ with AddressSanitizer + UndefinedBehaviorSanitizer and runs the suite again.
#
#   tests/run.sh              unit, storage, integration, deploy and reflection-client tests
#   tests/run.sh --sanitize   the same, then again under ASan+UBSan (what CI runs)
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j "$jobs"
ctest --test-dir build --output-on-failure -j "$jobs"

if [ "${1:-}" = "--sanitize" ]; then
  # Tools are not needed under the sanitizers; PCL/OpenCV/gRPC themselves are not instrumented.
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DORTHONET_SANITIZE=ON >/dev/null
  cmake --build build-asan -j "$jobs"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure -j "$jobs"
fi
