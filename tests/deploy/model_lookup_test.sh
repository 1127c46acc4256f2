#!/usr/bin/env bash
# Where orthonetd finds its model when cnn_model is not set, run on the built binary:
#   tests/deploy/model_lookup_test.sh BUILT_ORTHONETD
# 1. In the build tree it takes build/share/orthonet/models (the build's copy), and --version
#    names the model and its sha256.
# 2. A copy of the binary with no share/orthonet/models beside its folder exits 2 before
#    serving, names every place it looked and how to run without a model, and creates nothing.
# 3. $ORTHONET_MODEL_DIR is looked at first; encoder = good needs no model at all.
set -euo pipefail
[ $# -eq 1 ] || { echo "usage: $0 BUILT_ORTHONETD" >&2; exit 2; }
daemon=$(realpath "$1")
fail() { echo "FAIL: $*" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
unset ORTHONET_MODEL_DIR

models=$(realpath "$(dirname "$daemon")/../share/orthonet/models")
model=$models/mobilenetv2-12-int8-dequant-f32.onnx
[ -f "$model" ] || fail "the build has no model at $model"
sha=$(sha256sum "$model" | cut -d' ' -f1)
version=$("$daemon" --version)
echo "$version"
grep -qx "model $model sha256 $sha" <<<"$version" || fail "--version does not name the build's model"
echo "ok   the build tree's binary takes the build's copy"

mkdir -p "$work/bin"
cp "$daemon" "$work/bin/orthonetd"
status=0
timeout 60 "$work/bin/orthonetd" --database "$work/memory.db" --listen 127.0.0.1:0 >"$work/log" 2>&1 || status=$?
cat "$work/log"
[ "$status" -eq 2 ] || fail "exit status $status without a model, expected 2"
grep -q "ORTHONET_MODEL_DIR is not set" "$work/log" || fail "the message does not mention ORTHONET_MODEL_DIR"
grep -q "$work/share/orthonet/models/mobilenetv2-12-int8-dequant-f32.onnx" "$work/log" ||
  fail "the message does not say where it looked"
grep -q "encoder = good" "$work/log" || fail "the message does not say how to run without a model"
[ ! -e "$work/memory.db" ] || fail "a daemon without its model created its database"
echo "ok   no model: exit 2 before serving, every place named"

version=$(ORTHONET_MODEL_DIR=$models "$work/bin/orthonetd" --version)
grep -qx "model $model sha256 $sha" <<<"$version" || fail "ORTHONET_MODEL_DIR was not used"
# It comes first: the build tree's binary, which has its own copy beside it, takes the other one.
mkdir -p "$work/models"
ln -s "$model" "$work/models/mobilenetv2-12-int8-dequant-f32.onnx"
version=$(ORTHONET_MODEL_DIR=$work/models "$daemon" --version)
grep -qx "model $work/models/mobilenetv2-12-int8-dequant-f32.onnx sha256 $sha" <<<"$version" ||
  fail "ORTHONET_MODEL_DIR does not come before the build tree's copy"
echo "ok   ORTHONET_MODEL_DIR, first"
version=$("$work/bin/orthonetd" --encoder good --version)
grep -q "^encoder good/" <<<"$version" || fail "encoder = good asks for a model"
echo "ok   encoder = good needs no model"
echo "PASS"
