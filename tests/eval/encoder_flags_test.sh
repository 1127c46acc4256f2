#!/usr/bin/env bash
# orthonetd and orthonet-eval take the encoder's settings under the same names: every good_* and
# cnn_* key of orthonetd --help that configures the encoder is a flag of each orthonet-eval mode,
# and the other way round (one table, core/src/encoders/encoder_keys.cpp, behind both). The CNN
# queue's keys (cnn_batch_*, cnn_queue_*) are the daemon's own.
#   encoder_flags_test.sh ORTHONETD ORTHONET_EVAL
set -euo pipefail
daemon=$("$1" --help | grep -oE '^  --(cnn|good)-[a-z-]+' | grep -vE -- '--cnn-(batch|queue)-' | sort)
[ -n "$daemon" ] || { echo "FAIL: orthonetd --help lists no encoder flag"; exit 1; }
status=0
for mode in offline open-ended sensor scenes; do
  eval_flags=$("$2" "$mode" --help 2>&1 | { grep -oE '^  --(cnn|good)-[a-z-]+' || true; } | sort -u)
  if [ "$daemon" != "$eval_flags" ]; then
    echo "FAIL: orthonet-eval $mode and orthonetd name the encoder's settings differently:"
    diff <(echo "$daemon") <(echo "$eval_flags") || true
    status=1
  fi
done
# A bad value gets the key's own message, as orthonetd gives it.
message=$("$2" offline --manifest none --cnn-input -5 2>&1 | head -1 || true)
case "$message" in
  *"'cnn_input' needs a non-negative number, got '-5'"*) ;;
  *) echo "FAIL: a bad --cnn-input said: $message"; status=1 ;;
esac
[ "$status" -eq 0 ] && echo "PASS: $(echo "$daemon" | wc -l) encoder keys, the same names in orthonetd and orthonet-eval"
exit "$status"
