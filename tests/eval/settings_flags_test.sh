#!/usr/bin/env bash
# orthonetd and orthonet-eval take the settings they share under the same names, from one table
# each (core/src/encoders/encoder_keys.cpp, geometry/cleanup_keys.cpp, scenes/scene_keys.cpp,
# memory/open_set_keys.cpp):
#   - every good_* / cnn_* key of orthonetd that configures the encoder is a flag of each
#     orthonet-eval mode, and the other way round (the CNN queue's cnn_batch_* / cnn_queue_* keys
#     are the daemon's own);
#   - every scene_* key is a flag of orthonet-eval scenes, and the other way round;
#   - every cleanup_* key, given its default, is taken by orthonet-eval sensor and offline;
#   - every unknown_* key is a flag of orthonet-eval sensor, and the other way round
#     (unknown_calibration is its --open-set calibrated|distance);
#   - a bad value gets the key's own message, as orthonetd gives it.
#   settings_flags_test.sh ORTHONETD ORTHONET_EVAL
set -euo pipefail
daemon_help=$("$1" --help)
flags() { { grep -oE "^  --($1)-[a-z-]+" || true; } | sort -u; }
status=0
fail() { echo "FAIL: $*"; status=1; }
same() {  # what, orthonetd's flags, orthonet-eval's
  [ -n "$2" ] || fail "orthonetd --help lists no $1 flag"
  [ "$2" = "$3" ] || { fail "$1: orthonetd and orthonet-eval name them differently:"; diff <(echo "$2") <(echo "$3") || true; }
}

encoder=$(echo "$daemon_help" | flags 'cnn|good' | grep -vE -- '--cnn-(batch|queue)-')
for mode in offline open-ended sensor scenes; do
  same "encoder ($mode)" "$encoder" "$("$2" "$mode" --help 2>&1 | flags 'cnn|good')"
done
same "scene" "$(echo "$daemon_help" | flags scene)" "$("$2" scenes --help 2>&1 | flags scene)"
same "open set" "$(echo "$daemon_help" | flags unknown | grep -v -- '--unknown-calibration')" \
  "$("$2" sensor --help 2>&1 | flags unknown)"

# Each cleanup key with orthonetd's default: taken (then --help ends the parsing with 0).
cleanup=$(echo "$daemon_help" | grep -E '^  --cleanup-' | sed -E 's/^  (--[a-z-]+) \(default ([^;]*);.*/\1 \2/')
[ -n "$cleanup" ] || fail "orthonetd --help lists no cleanup flag"
# All of them in one call per mode (each orthonet-eval start costs a quarter of a second); one
# by one only to name the flag when that call fails.
read -r -a all_cleanup <<<"$(tr '\n' ' ' <<<"$cleanup")"
for mode in sensor offline; do
  "$2" "$mode" "${all_cleanup[@]}" --help >/dev/null 2>&1 && continue
  while read -r flag default; do
    "$2" "$mode" "$flag" "$default" --help >/dev/null 2>&1 || fail "orthonet-eval $mode does not take $flag $default"
  done <<<"$cleanup"
done

eval_binary=$2
check_message() {  # expected message, then orthonet-eval's arguments
  local expected=$1 message
  shift
  message=$("$eval_binary" "$@" 2>&1 | head -1 || true)
  [[ $message == *"$expected"* ]] || fail "orthonet-eval $* said: $message"
}
check_message "'cnn_input' needs a non-negative number, got '-5'" offline --manifest none --cnn-input -5
check_message "cleanup_outlier_stddev must be between 0.1 and 100" sensor --manifest none \
  --cleanup-outlier-stddev 0
check_message "scene_max_objects must be" scenes --scene-max-objects 0
check_message "unknown_quantile must be between 0.5 and 1" sensor --manifest none \
  --unknown-quantile 2
check_message "unknown_neighbours must be between 1 and 64" sensor --manifest none \
  --open-set-neighbours 0

[ "$status" -eq 0 ] && echo "PASS: $(echo "$encoder" | wc -l) encoder, $(echo "$cleanup" | wc -l) cleanup, $(echo "$daemon_help" | flags scene | wc -l) scene and $(echo "$daemon_help" | flags unknown | grep -vc -- '--unknown-calibration') open-set keys under the same names in orthonetd and orthonet-eval"
exit "$status"
