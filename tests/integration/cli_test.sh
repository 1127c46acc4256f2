#!/usr/bin/env bash
# The orthonet CLI against a live daemon (run by with_daemon.sh):
#   cli_test.sh ORTHONET_CLI HOST:PORT SHARED_DIR
# Bulk import of a manifest subset (twice with the same request-id prefix: stored once), teaching
# a folder, inspecting and editing the memory, and the exit statuses.
set -euo pipefail
cli=$1 target=$2 shared=$3
o() { "$cli" --target "$target" --client cli-test "$@"; }
fail() { echo "FAIL: $*" >&2; exit 1; }
manifest=$shared/datasets/modelnet10/manifest.csv

out=$(o import "$manifest" --split train --limit-per-class 3 --batch 2 --request-id bulk-1 2>/dev/null)
echo "$out"
grep -q "imported 30 views into 10 categories" <<<"$out" || fail "import summary: $out"
# Same prefix again: every batch is recognised as already applied.
o import "$manifest" --split train --limit-per-class 3 --batch 2 --request-id bulk-1 >/dev/null 2>&1
views=$(o --json info | sed -n 's/.*"views": "\([0-9]*\)".*/\1/p')
[ "$views" = 30 ] || fail "after re-import expected 30 views, got $views"

# Complete models also stored as camera views: 1 + 2 views per file.
out=$(o import "$manifest" --split test --limit-per-class 1 --camera-views 2 2>/dev/null)
grep -q "imported 10 views into 10 categories.*(30 views stored)" <<<"$out" ||
  fail "import with camera views: $out"
views=$(o --json info | sed -n 's/.*"views": "\([0-9]*\)".*/\1/p')
[ "$views" = 60 ] || fail "after importing with camera views expected 60 views, got $views"

# A folder stands for its .pcd files; named as one object, they count once (TeachRequest.object).
folder=$(mktemp -d)
cp "$shared"/datasets/modelnet10/chair/test/chair_089{2,3}.pcd "$folder"/
out=$(o teach --category chair --object-name "two chairs" "$folder")
rm -rf "$folder"
grep -q "stored 2 view(s) in 'chair'" <<<"$out" || fail "folder teach: $out"
# 3 imported views, a model with its 2 camera views (one object) and the named pair.
o categories | grep -q "^chair *8 views, 5 objects" || fail "chair should hold 8 views of 5 objects"
o category --category chair | grep -c "object two chairs$" | grep -qx 2 || fail "named views"

o category --category chair | grep -c "^  view " | grep -qx 8 || fail "category listing"
# A stored view as the CNN sees it: three PNG files.
first=$(o category --category chair | sed -n 's/^  view \([0-9]*\) .*/\1/p' | head -1)
pictures=$(mktemp -d)
out=$(o view-images --view-id "$first" --image "$pictures/chair")
grep -q "view $first of chair" <<<"$out" || fail "view-images: $out"
for plane in front top right-side; do
  [ "$(head -c 4 "$pictures/chair-$plane.png" | tail -c 3)" = PNG ] || fail "no $plane PNG"
done
rm -rf "$pictures"
status=0
o view-images --view-id 999999 2>/dev/null || status=$?
[ "$status" -eq 1 ] || fail "view-images of no view: exit $status, expected 1"
o rename --category chair --new-name seat >/dev/null
o forget --category seat | grep -q "forgot seat (8 views)" || fail "forget"
o stats | grep -q "^Teach" || fail "stats lists Teach"

# A whole frame: one line per object and a picture of them; teaching the first one by its index.
scene=$shared/datasets/mosd/learn/learn0.pcd
png=$(mktemp --suffix=.png)
out=$(o scene --image "$png" "$scene")
echo "$out"
grep -q "object(s) on a plane" <<<"$out" || fail "scene summary: $out"
[ "$(grep -c ' view_id ' <<<"$out")" -ge 2 ] || fail "scene lists its objects: $out"
# A PNG of the camera's 640 x 480 view (the IHDR chunk's width and height).
[ "$(head -c 8 "$png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "not a PNG"
[ "$(head -c 24 "$png" | tail -c 8 | od -An -tu1 | tr -s ' ')" = " 0 0 2 128 0 0 1 224" ] ||
  fail "picture is not 640 x 480"
rm -f "$png"
# The same picture as a JPEG (by its name), and a name that says neither.
jpg=$(mktemp --suffix=.JPG)
o scene --image "$jpg" "$scene" >/dev/null
[ "$(head -c 3 "$jpg" | od -An -tx1 | tr -d ' \n')" = ffd8ff ] || fail "not a JPEG"
[ "$(stat -c %s "$jpg")" -gt 10000 ] || fail "JPEG of $(stat -c %s "$jpg") bytes"
rm -f "$jpg"
status=0; err=$(o scene --image "${png%.png}.bmp" "$scene" 2>&1 >/dev/null) || status=$?
[ "$status" = 1 ] || fail "scene --image picture.bmp should exit 1, got $status"
grep -q "written as .png or .jpg" <<<"$err" || fail "scene --image picture.bmp said: $err"
out=$(o teach --category box --scene "$scene" --object 1)
grep -q "stored 1 view(s) in 'box' (new category)" <<<"$out" || fail "teach --scene: $out"
status=0; o teach --category box --scene "$scene" --object 99 2>/dev/null || status=$?
[ "$status" = 1 ] || fail "teach --object beyond the scene's objects should exit 1, got $status"
o forget --category box >/dev/null
# A still camera's stream: the second frame's objects continue the first's tracks.
out=$(o scene --stream cli-cam "$scene" "$scene")
echo "$out"
[ "$(grep -c 'track cli-cam/[0-9]* (2 views)' <<<"$out")" -ge 2 ] || fail "scene --stream: $out"
status=0; o scene "$scene" "$scene" 2>/dev/null || status=$?
[ "$status" = 2 ] || fail "scene with two frames and no --stream should exit 2, got $status"

# A track: three views of one object in one call, each answered with the track's answer so far;
# then taught by the track (its key views) and corrected by it.
m=$shared/datasets/modelnet10
out=$(o recognize --track bed-1 "$m"/bed/test/bed_05{16,17,18}.pcd)
echo "$out"
[ "$(grep -c 'track bed-1 (' <<<"$out")" = 3 ] || fail "recognize --track prints a line per view: $out"
grep -q "track bed-1 (3 views)" <<<"$out" || fail "the third view's track holds 3 views: $out"
out=$(o teach --category bunk --track bed-1)
grep -q "stored [1-3] view(s) in 'bunk' (new category)" <<<"$out" || fail "teach --track: $out"
out=$(o correct --category cot --track bed-1)
grep -q "in 'cot'" <<<"$out" || fail "correct --track: $out"
status=0; o teach --category bunk --track never-seen 2>/dev/null || status=$?
[ "$status" = 1 ] || fail "teach --track of an unknown track should exit 1, got $status"
status=0; o correct --category cot --track bed-1 --view-id 123 2>/dev/null || status=$?
[ "$status" = 2 ] || fail "correct with --track and --view-id should exit 2, got $status"
o forget --category bunk >/dev/null
o forget --category cot >/dev/null

# The classifier head: trained (waiting, with progress), then it decides for what it knows.
out=$(o train-classifier --epochs 100 --hidden 32 2>/dev/null)
echo "$out"
grep -q "head trained on 54 views of 9 categories" <<<"$out" || fail "train-classifier: $out"
o classifier | grep -q "head ready" || fail "classifier info"
out=$(o recognize "$shared"/datasets/modelnet10/toilet/train/toilet_0001.pcd)
grep -q "decided by the head" <<<"$out" || fail "recognize with a head: $out"
status=0; o train-classifier --hidden 0 2>/dev/null || status=$?
[ "$status" = 2 ] || fail "train-classifier --hidden 0 should exit 2, got $status"
status=0; o train-classifier --frames every 2>/dev/null || status=$?
[ "$status" = 2 ] || fail "train-classifier --frames every should exit 2, got $status"

# A manifest with an object column: rows of one object are taught as one (TeachRequest.object),
# so 5 files of 2 named objects and 1 of none make 3 objects; batches never mix objects.
listing=$(mktemp -d)
m=$shared/datasets/modelnet10/chair/train
printf 'path,category,object\n' >"$listing/objects.csv"
for f in chair_0001 chair_0002 chair_0003; do printf '%s,stool,first\n' "$m/$f.pcd"; done >>"$listing/objects.csv"
for f in chair_0004 chair_0005; do printf '%s,stool,second\n' "$m/$f.pcd"; done >>"$listing/objects.csv"
printf '%s,stool,\n' "$m/chair_0006.pcd" >>"$listing/objects.csv"
out=$(o import "$listing/objects.csv" --batch 2 2>/dev/null)
rm -rf "$listing"
grep -q "imported 6 views into 1 categories" <<<"$out" || fail "import with objects: $out"
o categories | grep -q "^stool *6 views, 3 objects" || fail "stool should hold 6 views of 3 objects"
o category --category stool | grep -c "object first$" | grep -qx 3 || fail "stool's first object"
o forget --category stool >/dev/null

# Exit statuses: 1 for a daemon error, 2 for bad usage.
status=0; o forget --category nothing 2>/dev/null || status=$?
[ "$status" = 1 ] || fail "forget of an unknown category should exit 1, got $status"
status=0; o import 2>/dev/null || status=$?
[ "$status" = 2 ] || fail "import without a manifest should exit 2, got $status"
status=0; o import /nonexistent.csv 2>/dev/null || status=$?
[ "$status" = 2 ] || fail "import of a missing manifest should exit 2, got $status"
echo "PASS cli"
