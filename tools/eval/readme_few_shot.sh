#!/usr/bin/env bash
# The README's few-shot example through a fresh orthonetd and the orthonet CLI: teach chair_0001-0003
# and table_0001-0003 of ModelNet10, recognize the first ten test files of each category, count.
#
#   tools/eval/readme_few_shot.sh [ORTHONETD_FLAGS...]      e.g. --unknown-calibration false
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${BUILD:-build}
shared=${ORTHONET_SHARED_DIR:-../shared}/datasets/modelnet10
port=${PORT:-50999}
dir=$(mktemp -d)
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$dir"' EXIT
"$build/server/orthonetd" --listen "127.0.0.1:$port" --database "$dir/memory.db" "$@" >"$dir/log" 2>&1 &
pid=$!
cli=("$build/client/orthonet" --target "127.0.0.1:$port")
for _ in $(seq 1 120); do "${cli[@]}" info >/dev/null 2>&1 && break; sleep 0.5; done
for c in chair table; do
  "${cli[@]}" teach --category "$c" "$shared/$c/train/${c}_000"{1,2,3}.pcd >/dev/null
done
right=0 unknown=0
for c in chair table; do
  for f in $(ls "$shared/$c/test/"*.pcd | head -10); do
    answer=$("${cli[@]}" recognize "$f" | head -1)
    echo "$c $(basename "$f"): $answer"
    case "$answer" in unknown*) unknown=$((unknown + 1)) ;; "$c "*) right=$((right + 1)) ;; esac
  done
done
echo "right $right of 20, unknown $unknown"
