#!/usr/bin/env bash
# orthonet-eval rgbd against a real orthonetd (GOOD, for time): every fold's held-out frames are
# asked as DepthImage requests with mask and colour, none is refused, and the answers beat
# chance. BUILD is the build tree.
set -euo pipefail
build=$1
cd "$(dirname "$0")/../.."
out=$(BUILD=$build tools/eval/with_scratch_daemon.sh --encoder good -- \
  "$build/tools/eval/orthonet-eval" rgbd --target '{target}' --per-category 3 --draws 1 --json)
echo "$out"
python3 - "$out" <<'PY'
import json, sys
r = json.loads(sys.argv[1])
assert r["folds"] == 6, r["folds"]
assert r["asked"] == 1711, r["asked"]      # every frame of every held-out instance, once
assert r["refused"] == 0, r["refused"]
assert r["mean_accuracy"] > 0.5, r["mean_accuracy"]
assert r["unknown"] == 0, r["unknown"]      # 3 views per category cannot turn anything away
PY
