#!/usr/bin/env bash
# Runs a command against a fresh orthonetd:
#   with_daemon.sh ORTHONETD [DAEMON_ARGS...] -- CMD ARGS...
# Any argument @TARGET@ of CMD is replaced by the daemon's host:port. The daemon gets a fresh
# database in a temp folder (flags override a --config file), removed afterwards.
set -euo pipefail
daemon=$1
shift
daemon_args=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do daemon_args+=("$1"); shift; done
[ "${1:-}" = "--" ] || { echo "usage: $0 ORTHONETD [DAEMON_ARGS...] -- CMD ARGS..." >&2; exit 2; }
shift
dir=$(mktemp -d)
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])' 2>/dev/null ||
       shuf -i 20000-60000 -n 1)
target=127.0.0.1:$port
"$daemon" "${daemon_args[@]}" --listen "$target" --database "$dir/memory.db" >"$dir/orthonetd.log" 2>&1 &
pid=$!
cleanup() {
  kill "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  rm -rf "$dir"
}
trap cleanup EXIT
# Up to 120 s (a sanitized daemon loading the CNN is slow); a daemon that never serves fails here,
# with its log, not later in the client as UNAVAILABLE.
serving=0
for _ in $(seq 1 1200); do
  grep -q "serving" "$dir/orthonetd.log" && { serving=1; break; }
  kill -0 "$pid" 2>/dev/null || { cat "$dir/orthonetd.log"; exit 1; }
  sleep 0.1
done
if [ "$serving" -ne 1 ]; then
  echo "orthonetd did not start serving within 120 s:"; cat "$dir/orthonetd.log"; exit 1
fi
args=()
for a in "$@"; do args+=("${a//@TARGET@/$target}"); done
status=0
"${args[@]}" || status=$?
if [ "$status" -ne 0 ]; then
  echo "---- orthonetd log ----"
  cat "$dir/orthonetd.log"
fi
exit "$status"
