#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (build-fuzz/, core only, ASan+UBSan) and runs each for
# SECONDS (default 15), both at once, from a seed corpus of real ModelNet10 PCD files. Exit
# status non-zero if a target finds a crash, a sanitizer report or a hang; the reproducer is left
# in build-fuzz/.
#   tests/fuzz/run.sh [SECONDS] [SHARED_DIR]
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-15}
shared=${2:-../shared}
command -v clang++ >/dev/null || { echo "fuzz: clang++ not installed (apt-get install clang libclang-rt-14-dev)" >&2; exit 1; }
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DORTHONET_FUZZ=ON \
  -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
  -DORTHONET_UNITY_BUILD="${ORTHONET_UNITY_BUILD:-OFF}" >/dev/null
rm -f build-fuzz/ccache-stats.log  # tests/run.sh reports this build's cache hits
cmake --build build-fuzz -j "$(nproc)"
corpus=$(mktemp -d)
trap 'rm -rf "$corpus"' EXIT
mkdir -p "$corpus/pcd" "$corpus/cloud"
for f in chair/train/chair_0001.pcd table/train/table_0001.pcd bed/test/bed_0516.pcd; do
  cp "$shared/datasets/modelnet10/$f" "$corpus/pcd/"
done
head -c 12288 "$shared/datasets/modelnet10/chair/train/chair_0001.pcd" >"$corpus/cloud/seed"
cd build-fuzz
# Both targets at once, each on its own core for its full time (one after the other, the phase
# took twice as long for the same executions per target).
targets=(pcd_fuzzer cloud_fuzzer)
pids=()
for target in "${targets[@]}"; do
  kind=${target%_fuzzer}
  echo "fuzz: $target for ${seconds} s"
  # -timeout: one input taking over 10 s counts as a hang.
  "tests/fuzz/$target" "$corpus/$kind" -max_total_time="$seconds" -timeout=10 -max_len=65536 \
    -print_final_stats=1 >"$target.log" 2>&1 &
  pids+=($!)
done
failed=0
for i in "${!targets[@]}"; do
  target=${targets[$i]}
  status=0
  wait "${pids[$i]}" || status=$?
  echo "fuzz: $target:"
  grep -E "^(stat::number_of_executed_units|stat::peak_rss_mb|Done)|SUMMARY|ERROR|crash-|timeout-" \
    "$target.log" || true
  if [ "$status" -ne 0 ]; then
    echo "fuzz: $target FAILED (status $status), see build-fuzz/$target.log" >&2
    failed=1
  fi
done
[ "$failed" -eq 0 ] || exit 1
echo "fuzz: no findings"
