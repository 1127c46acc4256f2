#!/usr/bin/env bash
# Runs a command against a throw-away orthonetd: a fresh database in a temporary folder on a
# loopback port, stopped when the command ends. "{target}" in the command becomes HOST:PORT.
#
#   tools/eval/with_scratch_daemon.sh [ORTHONETD_FLAGS...] -- COMMAND...
#   e.g. tools/eval/with_scratch_daemon.sh --unknown-calibration false -- \
#          build/tools/eval/orthonet-eval rgbd --target {target} --per-category 3
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${BUILD:-build}
flags=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do flags+=("$1"); shift; done
[ $# -gt 0 ] || { echo "usage: $0 [ORTHONETD_FLAGS...] -- COMMAND..." >&2; exit 2; }
shift
port=${PORT:-$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')}
dir=$(mktemp -d)
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$dir"' EXIT
"$build/server/orthonetd" --listen "127.0.0.1:$port" --database "$dir/memory.db" \
  --log-level warn ${flags[@]+"${flags[@]}"} >"$dir/log" 2>&1 &
pid=$!
for _ in $(seq 1 120); do
  "$build/client/orthonet" --target "127.0.0.1:$port" info >/dev/null 2>&1 && break
  kill -0 "$pid" 2>/dev/null || { cat "$dir/log" >&2; exit 1; }
  sleep 0.5
done
cmd=()
for a in "$@"; do cmd+=("${a//\{target\}/127.0.0.1:$port}"); done
"${cmd[@]}"
