#!/usr/bin/env bash
# The Debian packages as a robot PC gets them: builds them from BUILD_DIR with cpack, runs
# lintian, installs them with apt, checks the installed files, runs the *installed* orthonetd
# with the installed config (memory in a temporary folder, loopback) and teaches/recognizes
# through the installed CLI, builds a program against orthonet-dev, then purges both and checks
# that the file system is as it was before the install.
#
#   tests/deploy/package_test.sh BUILD_DIR SHARED_DIR
#
# Installs into /usr, /etc and /lib: run it as root on a throwaway machine (CI), never on a
# machine where orthonet is installed for real. Exit status: 0 ok, 1 a check failed, 2 bad usage.
set -euo pipefail

[ $# -eq 2 ] || { echo "usage: $0 BUILD_DIR SHARED_DIR" >&2; exit 2; }
build=$(realpath "$1")
shared=$(realpath "$2")
[ "$(id -u)" -eq 0 ] || { echo "$0: installs packages: run as root (CI does)" >&2; exit 2; }
if dpkg-query -W -f='${Status}' orthonet 2>/dev/null | grep -q "install ok"; then
  echo "$0: orthonet is installed on this machine already; refusing to replace it" >&2
  exit 2
fi
command -v lintian >/dev/null || { echo "$0: lintian missing (deploy/setup.sh --deps)" >&2; exit 2; }

work=$(mktemp -d)
pid=""
console_pid=""
lintian_pid=""
installed=0
# A failed check still leaves the machine without the packages.
cleanup() {
  for p in $pid $console_pid $lintian_pid; do kill "$p" 2>/dev/null; wait "$p" 2>/dev/null || true; done
  if [ "$installed" -eq 1 ]; then
    DEBIAN_FRONTEND=noninteractive apt-get purge -y -q orthonet orthonet-dev orthonet-classifier >/dev/null 2>&1 || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo; echo "==> $*"; }

# What the packages may touch; compared before the install and after the purge.
snapshot() {
  find /usr /etc /lib /opt /var/lib -xdev \
    -path /var/lib/dpkg -prune -o -path /var/lib/apt -prune -o -path /var/lib/ucf -prune -o \
    -path /etc/ld.so.cache -prune -o -print 2>/dev/null | sort
}

step "cpack -G DEB"
(cd "$work" && cpack -G DEB --config "$build/CPackConfig.cmake" -B "$work/out" >"$work/cpack.log" 2>&1) ||
  { cat "$work/cpack.log"; fail "cpack"; }
deb=$(ls "$work"/out/orthonet_*_amd64.deb)
dev=$(ls "$work"/out/orthonet-dev_*_amd64.deb)
head=$(ls "$work"/out/orthonet-classifier_*_amd64.deb)
ls -l "$deb" "$dev" "$head"
dpkg-deb --info "$head" | grep -E '^ (Package|Version|Depends|Recommends):'
dpkg-deb -f "$head" Depends | grep -q libtorch || fail "orthonet-classifier does not depend on libtorch"
dpkg-deb -f "$deb" Depends | grep -q torch && fail "orthonet itself depends on libtorch"
echo "--- dpkg -c ${head##*/}"
dpkg -c "$head"
dpkg-deb --info "$deb"
dpkg-deb --info "$dev" | grep -E '^ (Package|Version|Depends):'
echo "--- dpkg -c ${deb##*/}"
dpkg -c "$deb"
echo "--- dpkg -c ${dev##*/}"
dpkg -c "$dev"

# lintian (one perl process, 9 s) reads the packages while they are installed and run below, on
# the core those steps leave idle; its report is printed and judged at the end.
lintian --fail-on error --display-info "$deb" "$dev" "$head" >"$work/lintian.log" 2>&1 &
lintian_pid=$!

step "apt-get install ./${deb##*/} ./${dev##*/} ./${head##*/}"
# systemd's own folder for DynamicUser= state (it makes it once and keeps it): made here if it is
# missing, so that the memory simulated below can go in it.
[ -d /var/lib/private ] || install -d -m 0700 /var/lib/private
snapshot >"$work/before"
installed=1
DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "$deb" "$dev" "$head" \
  >"$work/apt.log" 2>&1 || { cat "$work/apt.log"; fail "apt-get install"; }
model=/usr/share/orthonet/models/mobilenetv2-12-int8-dequant-f32.onnx
for f in /usr/bin/orthonetd /usr/bin/orthonet /usr/bin/orthonet-eval "$model" \
  /usr/share/orthonet/models/README.md /lib/systemd/system/orthonetd.service \
  /etc/orthonet/orthonetd.conf /usr/share/doc/orthonet/copyright /usr/share/doc/orthonet/changelog.gz \
  /usr/lib/python3/dist-packages/orthonet/client.py \
  /usr/lib/python3/dist-packages/orthonet/v1/orthonet_pb2_grpc.py \
  /usr/include/orthonet/client/client.h /usr/include/orthonet/v1/orthonet.grpc.pb.h \
  /usr/lib/liborthonet_client.a /usr/lib/cmake/orthonet/orthonetConfig.cmake \
  /usr/share/man/man1/orthonetd.1.gz /usr/share/man/man1/orthonet.1.gz \
  /usr/bin/orthonet-console /lib/systemd/system/orthonet-console.service \
  /usr/share/man/man1/orthonet-console.1.gz; do
  [ -e "$f" ] || fail "$f is not installed"
done
echo "ok   installed files are where they belong"
dpkg-query -W -f='${Conffiles}\n' orthonet | grep -q '/etc/orthonet/orthonetd.conf' ||
  fail "/etc/orthonet/orthonetd.conf is not a conffile"
echo "ok   /etc/orthonet/orthonetd.conf is a conffile"
cmp "$model" "$shared/models/mobilenetv2-12-int8-dequant-f32.onnx" || fail "the installed model differs"
grep -q '^ExecStart=/usr/bin/orthonetd --config /etc/orthonet/orthonetd.conf$' \
  /lib/systemd/system/orthonetd.service || fail "the installed unit does not start /usr/bin/orthonetd"

step "systemd-analyze verify /lib/systemd/system/orthonetd.service"
verify=$(systemd-analyze verify --man=no --recursive-errors=no /lib/systemd/system/orthonetd.service 2>&1) ||
  { echo "$verify"; fail "systemd-analyze verify"; }
if grep -q orthonetd <<<"$verify"; then echo "$verify"; fail "systemd-analyze verify complains"; fi
echo "ok   no problems"

step "systemd-analyze verify /lib/systemd/system/orthonet-console.service; installed disabled"
verify=$(systemd-analyze verify --man=no --recursive-errors=no /lib/systemd/system/orthonet-console.service 2>&1) ||
  { echo "$verify"; fail "systemd-analyze verify"; }
if grep -q orthonet-console <<<"$verify"; then echo "$verify"; fail "systemd-analyze verify complains"; fi
for unit in orthonetd orthonet-console; do
  ! ls /etc/systemd/system/*.wants/$unit.service >/dev/null 2>&1 || fail "the install enabled $unit"
done
echo "ok   no problems; neither unit enabled"

step "orthonetd --version (installed)"
version=$(/usr/bin/orthonetd --config /etc/orthonet/orthonetd.conf --version)
echo "$version"
sha=$(sha256sum "$model" | cut -d' ' -f1)
grep -q "^encoder cnn/" <<<"$version" || fail "--version names no cnn encoder"
grep -qx "model $model sha256 $sha" <<<"$version" || fail "--version does not give the model's sha256"
grep -q "^cnn engine opencv " <<<"$version" || fail "--version: the default cnn_engine is not opencv"
# With orthonet-classifier installed, cnn_engine auto finds its libtorch CNN module.
/usr/bin/orthonetd --config /etc/orthonet/orthonetd.conf --cnn-engine auto --version | grep -q "^cnn engine torch " ||
  fail "--version: cnn_engine auto did not run the installed libtorch engine"

step "the installed orthonetd, moved where no model is beside it, says where it looked"
mkdir -p "$work/elsewhere/bin"
cp /usr/bin/orthonetd "$work/elsewhere/bin/"
status=0
env -u ORTHONET_MODEL_DIR "$work/elsewhere/bin/orthonetd" --database "$work/none.db" \
  >"$work/nomodel.log" 2>&1 || status=$?
cat "$work/nomodel.log"
[ "$status" -eq 2 ] || fail "exit status $status, expected 2"
grep -q "$work/elsewhere/share/orthonet/models/mobilenetv2-12-int8-dequant-f32.onnx" "$work/nomodel.log" ||
  fail "the message does not say where it looked"
grep -q "encoder = good" "$work/nomodel.log" || fail "the message does not say how to run without a model"
[ ! -e "$work/none.db" ] || fail "a daemon without its model created a database"

step "the installed orthonetd with the installed config; teach and recognize with the installed CLI"
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
target=127.0.0.1:$port
/usr/bin/orthonetd --config /etc/orthonet/orthonetd.conf --database "$work/memory.db" \
  --listen "$target" >"$work/orthonetd.log" 2>&1 &
pid=$!
for _ in $(seq 1 300); do
  grep -q "serving" "$work/orthonetd.log" && break
  kill -0 "$pid" 2>/dev/null || { cat "$work/orthonetd.log"; fail "orthonetd exited"; }
  sleep 0.1
done
grep -q "serving" "$work/orthonetd.log" || { cat "$work/orthonetd.log"; fail "orthonetd never served"; }
grep -q "cnn_model = $model" "$work/orthonetd.log" || fail "orthonetd did not take the installed model"
m=$shared/datasets/modelnet10
cli() { /usr/bin/orthonet --target "$target" --timeout 120 "$@"; }
cli teach --category chair "$m"/chair/train/chair_000{1,2,3}.pcd
cli teach --category table "$m"/table/train/table_000{1,2,3}.pcd
cli --json info | tee "$work/info.json"
python3 - "$work/info.json" <<'EOF'
import json, sys
info = json.load(open(sys.argv[1]))
assert info["encoder"] == "cnn", info
assert int(info["views"]) == 6, info
EOF
# A taught view comes back as its own category whatever the vote (its own descriptor is among
# its category's nearest); an unseen one is shown, not judged (accuracy is the accuracy suite's).
for f in "$m"/chair/train/chair_0001.pcd "$m"/table/train/table_0002.pcd; do
  want=$(basename "$f" | cut -d_ -f1)
  cli --json recognize "$f" >"$work/answer.json"
  got=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["category"])' "$work/answer.json")
  [ "$got" = "$want" ] || { cat "$work/answer.json"; fail "$f recognized as '$got', expected '$want'"; }
done
cli recognize "$m"/chair/test/chair_0890.pcd
echo "ok   taught 6 views through the installed CLI, a taught chair and table recognized"
# The installed daemon finds the installed libtorch module and trains a head with it.
cli train-classifier --epochs 20 | grep -q "head trained on 6 views of 2 categories" ||
  fail "the installed daemon did not train a classifier head"
cli --json recognize "$m"/chair/train/chair_0001.pcd | grep -q '"decided_by": "DECIDER_HEAD"' ||
  fail "the trained head does not decide"
cli --json classifier | grep -q '"module_path": "/usr/lib/orthonet/modules/liborthonet_torch_classifier.so"' ||
  { cli --json classifier; fail "the head did not come from the installed module"; }
echo "ok   a classifier head trained with the installed module, and it decides"

step "the installed orthonet-console shows the installed daemon's memory"
cport=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
/usr/bin/orthonet-console --target "$target" --listen "127.0.0.1:$cport" >"$work/console.log" 2>&1 &
console_pid=$!
for _ in $(seq 1 100); do grep -q "serving" "$work/console.log" && break; sleep 0.1; done
get() {  # URL [HEADER VALUE]: the body (python3 is on every machine this test runs on; curl is not)
  python3 -c 'import sys, urllib.request as u; r = u.Request(sys.argv[1], headers=dict([sys.argv[2:4]]) if len(sys.argv) > 3 else {}); print(u.urlopen(r, timeout=30).read().decode())' "$@"
}
page=$(get "http://127.0.0.1:$cport/") || { cat "$work/console.log"; fail "the console serves no page"; }
grep -q "<title>orthonet console</title>" <<<"$page" || fail "the console's page is not the console"
categories=$(get "http://127.0.0.1:$cport/api/categories" X-Orthonet-Console 1)
grep -q '"name":"chair"' <<<"$categories" || { echo "$categories"; fail "the console does not list chair"; }
kill "$console_pid"
wait "$console_pid" || true
console_pid=""
echo "ok   the page, and the memory's categories through it"

step "the Python client from dist-packages"
# Byte code is written as for any user (the purge check below then covers its removal).
env -u PYTHONPATH -u PYTHONDONTWRITEBYTECODE /usr/bin/python3 - "$target" <<'EOF'
import sys
import orthonet
client = orthonet.Client(sys.argv[1])
info = client.get_memory_info()
assert info.encoder == "cnn" and info.views == 6, info
print("ok   python3 -c 'import orthonet' from", orthonet.__file__)
EOF

step "a program built against orthonet-dev (find_package(orthonet CONFIG), orthonet::client)"
mkdir -p "$work/consumer"
cat >"$work/consumer/CMakeLists.txt" <<'EOF'
cmake_minimum_required(VERSION 3.22)
project(consumer CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(orthonet 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE orthonet::client)
EOF
cat >"$work/consumer/main.cpp" <<'EOF'
#include <orthonet/client/client.h>

#include <iostream>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  orthonet::Client client(argv[1]);
  const auto info = client.GetMemoryInfo();
  if (!info.ok()) {
    std::cerr << info.status.error_message() << "\n";
    return 1;
  }
  std::cout << info.response.encoder() << " " << info.response.views() << "\n";
  return 0;
}
EOF
(cmake -S "$work/consumer" -B "$work/consumer/build" -G Ninja >"$work/consumer.log" 2>&1 &&
  cmake --build "$work/consumer/build" >>"$work/consumer.log" 2>&1) || { cat "$work/consumer.log"; fail "the consumer does not build"; }
[ "$("$work/consumer/build/consumer" "$target")" = "cnn 6" ] || fail "the consumer got another answer"
echo "ok   the consumer built and asked the daemon: cnn 6"
kill "$pid"
wait "$pid" || true
pid=""

step "apt-get remove orthonet keeps the config; installing it again leaves the unit unmasked"
DEBIAN_FRONTEND=noninteractive apt-get remove -y -q orthonet >"$work/remove.log" 2>&1 ||
  { cat "$work/remove.log"; fail "apt-get remove"; }
[ -f /etc/orthonet/orthonetd.conf ] || fail "remove took the conffile"
[ "$(readlink /etc/systemd/system/orthonetd.service)" = /dev/null ] ||
  fail "a removed package's unit is not masked"
DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "$deb" \
  >"$work/reinstall.log" 2>&1 || { cat "$work/reinstall.log"; fail "apt-get install again"; }
[ ! -e /etc/systemd/system/orthonetd.service ] && [ ! -L /etc/systemd/system/orthonetd.service ] ||
  fail "the reinstalled unit is still masked: systemctl enable would fail"
echo "ok   remove kept the config and masked the unit, the reinstall unmasked it"

# What systemd's StateDirectory= makes under DynamicUser= when the service has run: the memory in
# /var/lib/private/orthonet, linked from /var/lib/orthonet. The purge must take it.
mkdir -p /var/lib/private/orthonet
cp "$work/memory.db" /var/lib/private/orthonet/memory.db
ln -s private/orthonet /var/lib/orthonet

step "apt-get purge orthonet orthonet-dev"
DEBIAN_FRONTEND=noninteractive apt-get purge -y -q orthonet orthonet-dev >"$work/purge.log" 2>&1 ||
  { cat "$work/purge.log"; fail "apt-get purge"; }
installed=0
snapshot >"$work/after"
if ! diff "$work/before" "$work/after"; then fail "the purge left the file system changed (diff above)"; fi
echo "ok   after the purge the file system is as before the install (memory and unit state included)"
step "lintian (errors fail; what it still says is explained in docs/packaging.md)"
lintian_status=0
wait "$lintian_pid" || lintian_status=$?
lintian_pid=""
cat "$work/lintian.log"
[ "$lintian_status" -eq 0 ] || fail "lintian reports errors"
echo "PASS: packages built, lint-free of errors, installed, run, purged"
