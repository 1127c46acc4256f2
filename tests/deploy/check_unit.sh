#!/usr/bin/env bash
# Checks a unit of deploy/ (orthonetd.service by default, orthonet-console.service) with
# systemd's own tools, offline: no running systemd (works in a container or CI) and no installed
# binary.
#
# Usage: tests/deploy/check_unit.sh PATH_TO_BUILT_BINARY [UNIT_FILE]
#
# 1. `systemd-analyze verify` on a copy of the unit whose ExecStart points at the built binary
#    (verify insists that the command exists and is executable). Fails on a non-zero status or on
#    any message about this unit (unknown keys, unparsable values, bad ExecStart, ...). Messages
#    about *other* units on the host (a container's odd unit files) are shown but ignored.
#    The --config file is only an argument to systemd; whether /etc/orthonet/orthonetd.conf
#    exists is the daemon's business at start-up, and verify never looks at it.
# 2. `systemd-analyze security --offline=yes`: prints the exposure score and what is still
#    exposed. Informational only, never fails the check.
#
# Exit status: 0 ok, 1 unit problem, 2 bad usage, 77 skipped (systemd-analyze missing; CTest can
# map this with SKIP_RETURN_CODE 77).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
unit_src="$(realpath -m "${2:-$here/../../deploy/orthonetd.service}")"

if [[ $# -lt 1 || $# -gt 2 ]]; then
  echo "usage: $0 PATH_TO_BUILT_ORTHONETD [UNIT_FILE]" >&2
  exit 2
fi
if [[ ! -f "$1" || ! -x "$1" ]]; then
  echo "FAIL: '$1' is not an executable file (build it first)" >&2
  exit 2
fi
if [[ ! -f "$unit_src" ]]; then
  echo "FAIL: unit file '$unit_src' not found" >&2
  exit 2
fi
unit_name="$(basename "$unit_src")"
# The binary the unit starts once installed: the first word of its ExecStart=.
installed_exec="$(sed -n 's/^ExecStart=\([^ ]*\).*/\1/p' "$unit_src" | head -1)"
if ! command -v systemd-analyze >/dev/null 2>&1; then
  echo "SKIP: systemd-analyze not found; install the Debian package 'systemd' to run this check" >&2
  exit 77
fi
binary="$(realpath "$1")"  # ExecStart= needs an absolute path
# Quote it for systemd's command-line syntax: spaces split words, \ and " are escapes and %
# starts a specifier.
quoted="${binary//\\/\\\\}"
quoted="${quoted//\"/\\\"}"
quoted="\"${quoted//%/%%}\""

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
unit="$tmp/$unit_name"  # keep the real name: messages are matched on it

# Rewrite only the executable of ExecStart, keeping its arguments (plain string operations, so
# no character in the path can be taken for sed syntax).
rewritten=0
while IFS= read -r line || [[ -n "$line" ]]; do
  if [[ "$line" == "ExecStart=$installed_exec"* ]]; then
    line="ExecStart=$quoted${line#"ExecStart=$installed_exec"}"
    rewritten=$((rewritten + 1))
  fi
  printf '%s\n' "$line"
done <"$unit_src" >"$unit"
if [[ $rewritten -ne 1 ]]; then
  echo "FAIL: expected exactly one 'ExecStart=$installed_exec ...' line in $unit_src, found $rewritten" >&2
  exit 1
fi
echo "unit:      $unit_src"
echo "verifying: $(grep '^ExecStart=' "$unit")"

# --man=no: Documentation= man pages need not be installed here.
# --recursive-errors=no: only this unit's own problems decide the exit status, not those of
# dependencies such as network.target in a stripped-down container.
status=0
output="$(systemd-analyze verify --man=no --recursive-errors=no "$unit" 2>&1)" || status=$?

own=()
other=()
if [[ -n "$output" ]]; then
  while IFS= read -r line; do
    if [[ "$line" == *"$tmp"* || "$line" == *"$unit_name"* ]]; then own+=("$line"); else other+=("$line"); fi
  done <<<"$output"
fi
for line in "${other[@]}"; do echo "note (not about this unit, ignored): $line"; done
if [[ $status -ne 0 || ${#own[@]} -gt 0 ]]; then
  echo "FAIL: systemd-analyze verify (status $status) reports problems with the unit:" >&2
  for line in "${own[@]}"; do echo "  ${line//$tmp\//}" >&2; done
  exit 1
fi
echo "ok   systemd-analyze verify: no problems"

# Exposure score: 0 = fully locked down, 10 = unprotected. Printed, never enforced.
sec_status=0
security="$(systemd-analyze security --offline=yes "$unit" 2>&1)" || sec_status=$?
if [[ $sec_status -ne 0 ]]; then
  echo "warning: systemd-analyze security --offline=yes failed (status $sec_status), no score:"
  echo "$security"
else
  echo "still exposed (systemd-analyze security):"
  grep '✗' <<<"$security" | sed -E 's/[[:space:]]+$//; s/^/  /' || echo "  nothing"
  grep 'Overall exposure level' <<<"$security" | sed 's/^→ *//'
fi
echo "PASS: $unit_src"
