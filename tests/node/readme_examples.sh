#!/usr/bin/env bash
# Runs the grpcurl examples of one markdown file (say README.md) verbatim against a fresh orthonetd,
# so the documentation cannot show commands that do not work:
#   readme_examples.sh ORTHONETD FILE.md SHARED_DIR
#
# Every fenced code block whose opening fence is exactly ```sh grpcurl is extracted, in order, and
# all of them run in ONE bash process with `set -euo pipefail` (so a shell variable set in one
# block is seen by the next). They run twice, each time against a fresh daemon in a fresh folder:
# once with the stand-in printing JSON field names in lowerCamelCase ("viewId") and once with the
# proto names ("view_id"), as a real grpcurl prints them against orthonetd (see grpcurl.js,
# ORTHONET_GRPCURL_JSON_NAMES), so an example that only works with one of them fails. With
# ORTHONET_GRPCURL_JSON_NAMES set to camel or proto, only that run is made. In each run:
#   - `grpcurl` on PATH is tests/node/grpcurl.js, a stand-in for grpcurl (not packaged for
#     Debian 12) that learns the API only through server reflection;
#   - the address localhost:50051 in the blocks is rewritten to the fresh daemon's address;
#   - the working directory is a temp folder holding chair.pcd, table.pcd and scene.pcd, copies of
#     SHARED_DIR/datasets/modelnet10/{chair,table}/train/{chair,table}_0001.pcd and
#     SHARED_DIR/datasets/mosd/learn/learn0.pcd (what the grpcurl walkthrough tells the reader to
#     copy, in a block that is not marked grpcurl).
# Each command is printed ("$ ..." and "> ..." for continuation lines) before it runs, then its
# output (stdout and stderr). What a block printed is then compared with the output the file
# documents for it (the plain ``` block right after it, where there is one) by
# documented_output.py: field names in either JSON spelling, run-to-run values (recent-view ids,
# times, latencies, byte counts, paths) masked, "..." for what the documentation abridges; so a
# stale documented answer fails. Exit status: 0 when every command succeeded and every
# documented output matched in every run; 1 otherwise, with the daemon's log; 2 on bad usage.
# A command that is meant to fail must be written so that it does not stop the script: either
# `! grpcurl ...`, which is run as `(! grpcurl ...)` so that it must really fail (bash's set -e
# ignores a command negated with `!`), or `grpcurl ... || true`, which may fail or not.
#
# The daemon is started by tests/integration/with_daemon.sh, which calls this script back as
#   readme_examples.sh --run HOST:PORT WORK_DIR
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
usage() { echo "usage: $0 ORTHONETD FILE.md SHARED_DIR" >&2; exit 2; }
# The token that stands for the daemon's address in the prepared script until it is known.
token=@ORTHONET_TARGET@

# ---- Second stage (under with_daemon.sh): run the prepared script against HOST:PORT. ----
if [ "${1:-}" = "--run" ]; then
  [ $# -eq 3 ] || usage
  target=$2
  work=$3
  prepared=$(<"$work/examples.sh")
  printf '%s\n' "${prepared//$token/$target}" >"$work/run.sh"
  names=${ORTHONET_GRPCURL_JSON_NAMES:-camel}
  echo "readme_examples: running $(cat "$work/count") grpcurl block(s) from $(cat "$work/readme") against $target, JSON names: $names"
  status=0
  rm -rf "$work/out"
  mkdir "$work/out"
  (cd "$work/cwd" && ORTHONET_DOC_OUT="$work/out" PATH="$work/bin:$PATH" bash "$work/run.sh") || status=$?
  if [ "$status" -eq 0 ]; then
    python3 "$here/documented_output.py" "$(cat "$work/readme")" "$work/out" || status=$?
  fi
  if [ "$status" -eq 0 ]; then
    echo "PASS readme examples ($names JSON names): $(cat "$work/count") grpcurl block(s) ran, their documented outputs match"
  else
    echo "FAIL readme examples ($names JSON names, status $status)"
  fi
  exit "$status"
fi

# ---- First stage: check the arguments, prepare the script, start the daemon. ----
[ $# -eq 3 ] || usage
daemon=$1
readme=$2
shared=$3
[ -x "$daemon" ] || { echo "$0: $daemon is not an executable" >&2; exit 2; }
[ -f "$readme" ] || { echo "$0: no markdown file at $readme" >&2; exit 2; }
case "${ORTHONET_GRPCURL_JSON_NAMES:-}" in
  '') conventions=(camel proto) ;;
  camel | proto) conventions=("$ORTHONET_GRPCURL_JSON_NAMES") ;;
  *) echo "$0: ORTHONET_GRPCURL_JSON_NAMES must be camel or proto" >&2; exit 2 ;;
esac
[ -d "$shared" ] || { echo "$0: no shared folder at $shared" >&2; exit 2; }
node=${NODE:-$(command -v node)} || { echo "$0: node not found" >&2; exit 1; }
[ -d "$here/node_modules" ] || { echo "$0: run 'npm ci --prefix tests/node' first" >&2; exit 1; }

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir "$work/bin"
printf '%s\n' "$readme" >"$work/readme"

# grpcurl on PATH: the stand-in.
cat >"$work/bin/grpcurl" <<EOF
#!/bin/sh
exec $(printf '%q' "$node") $(printf '%q' "$here/grpcurl.js") "\$@"
EOF
chmod +x "$work/bin/grpcurl"

# The blocks, as "LINE<TAB>TEXT" records each ended by \036 (ASCII RS; mawk cannot print NUL):
# LINE is the file's line of the opening fence.
blocks=$(awk '
  BEGIN { inside = 0 }
  inside && /^[ ]*```[ \t]*$/ { printf "%s\036", text; inside = 0; next }
  inside { text = text $0 "\n"; next }
  /^```sh grpcurl[ \t]*$/ { inside = 1; start = NR; text = NR "\t"; next }
  END { if (inside) { print start; exit 1 } }
' "$readme") || {
  echo "FAIL: the \`\`\`sh grpcurl block at $readme line ${blocks##*$'\036'} is not closed" >&2
  exit 1
}

# A command is complete when bash can parse it without complaint and it does not end with a
# line continuation (bash -n accepts a trailing backslash and warns on an open here-document).
complete() {
  [[ $1 != *\\$'\n' ]] && [ -z "$(bash -n <<<"$1" 2>&1)" ]
}

script=$work/examples.sh
# Each command's output goes to $ORTHONET_DOC_OUT/command.txt, is then printed (fd 3, the
# console) and appended to LINE.txt, what its block printed (documented_output.py compares it).
{
  echo 'set -euo pipefail'
  echo 'exec 3>&1 2>&1'
  echo 'readme_line=0'
  # shellcheck disable=SC2016 # expanded when the trap fires, in the examples' shell
  printf 'readme_file=%q\n' "${readme##*/}"
  printf 'trap %q ERR\n' 'status=$?; exec >&3 2>&3; cat "$ORTHONET_DOC_OUT/command.txt"; echo "FAIL: the command above ($readme_file block at line $readme_line) exited with status $status"'
} >"$script"

count=0
while IFS= read -r -d $'\036' record; do
  line=${record%%$'\t'*}
  text=${record#*$'\t'}
  text=${text//localhost:50051/$token}
  count=$((count + 1))
  {
    printf 'readme_line=%s\n' "$line"
    printf 'printf "\\n%%s\\n" %q\n' "# ---- ${readme##*/} line $line (grpcurl block $count) ----"
  } >>"$script"
  acc=''
  while IFS= read -r l; do
    acc+="$l"$'\n'
    complete "$acc" || continue
    if [[ $acc = *[![:space:]]* ]]; then
      prefix='$ '
      {
        printf '%s' "printf '%s\\n'"
        while IFS= read -r p; do printf ' %q' "$prefix$p"; prefix='> '; done <<<"${acc%$'\n'}"
        # bash's set -e ignores a command negated with "!", so a line "! grpcurl ..."
        # (a request meant to fail) runs in a subshell, whose status set -e does check.
        printf '\nexec >"$ORTHONET_DOC_OUT/command.txt" 2>&1\n'
        if [[ $acc = '!'[[:space:]]* ]]; then printf '(\n%s)\n' "$acc"; else printf '%s' "$acc"; fi
        printf 'exec >&3 2>&3\ntee -a "$ORTHONET_DOC_OUT/%s.txt" <"$ORTHONET_DOC_OUT/command.txt"\n' "$line"
      } >>"$script"
    fi
    acc=''
  done <<<"${text%$'\n'}"
  if [[ $acc = *[![:space:]]* ]]; then
    echo "FAIL: the grpcurl block at $readme line $line ends inside a command:" >&2
    printf '%s' "$acc" >&2
    exit 1
  fi
done <<<"$blocks"
[ "$count" -gt 0 ] || { echo "FAIL: found no \`\`\`sh grpcurl block in $readme" >&2; exit 1; }
echo "$count" >"$work/count"

# One run per JSON-name convention, each with a fresh daemon and a fresh working directory.
status=0
for names in "${conventions[@]}"; do
  rm -rf "$work/cwd"
  mkdir "$work/cwd"
  cp "$shared/datasets/modelnet10/chair/train/chair_0001.pcd" "$work/cwd/chair.pcd"
  cp "$shared/datasets/modelnet10/table/train/table_0001.pcd" "$work/cwd/table.pcd"
  cp "$shared/datasets/mosd/learn/learn0.pcd" "$work/cwd/scene.pcd"
  chmod u+w "$work/cwd/"*.pcd
  ORTHONET_GRPCURL_JSON_NAMES=$names "$here/../integration/with_daemon.sh" "$daemon" -- \
    "$here/readme_examples.sh" --run @TARGET@ "$work" || status=1
done
exit "$status"
