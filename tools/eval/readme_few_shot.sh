#!/usr/bin/env bash
# The README's few-shot example through a fresh orthonetd and the orthonet CLI: teach chair_0001-0003
# and table_0001-0003 of ModelNet10, recognize the first ten test files of each category, count.
#
#   tools/eval/readme_few_shot.sh [ORTHONETD_FLAGS...]      e.g. --unknown-calibration false
set -euo pipefail
cd "$(dirname "$0")/../.."
export BUILD=${BUILD:-build}
export SHARED=${ORTHONET_SHARED_DIR:-../shared}/datasets/modelnet10
exec tools/eval/with_scratch_daemon.sh "$@" -- bash -c '
  set -euo pipefail
  cli=("$BUILD/client/orthonet" --target "$1")
  for c in chair table; do
    "${cli[@]}" teach --category "$c" "$SHARED/$c/train/${c}_000"{1,2,3}.pcd >/dev/null
  done
  right=0 unknown=0
  for c in chair table; do
    for f in $(ls "$SHARED/$c/test/"*.pcd | head -10); do
      answer=$("${cli[@]}" recognize "$f" | head -1)
      echo "$c $(basename "$f"): $answer"
      case "$answer" in unknown*) unknown=$((unknown + 1)) ;; "$c "*) right=$((right + 1)) ;; esac
    done
  done
  echo "right $right of 20, unknown $unknown"' _ '{target}'
