#!/usr/bin/env bash
# docs/configuration.md is generated from the configuration table (server/daemon/config_table.cpp): this fails
# when the committed page is not what the built orthonetd prints, so a help text, a default or a
# key cannot change without the page.
#   tests/deploy/configuration_docs_test.sh BUILT_ORTHONETD docs/configuration.md
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: $0 BUILT_ORTHONETD CONFIGURATION_MD" >&2; exit 2; }
if diff -u "$2" <("$1" --help-markdown); then
  echo "PASS: $2 is what orthonetd --help-markdown prints"
else
  echo "FAIL: $2 is stale; regenerate it: build/server/orthonetd --help-markdown > docs/configuration.md" >&2
  exit 1
fi
