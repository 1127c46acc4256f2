#!/usr/bin/env bash
# One-step setup on Debian 12: installs the packages in deploy/debian-packages.txt, the Node test
# client's npm packages, and builds everything into build/ (Release with debug info).
#
#   deploy/setup.sh            install + build
#   deploy/setup.sh --deps     install only
set -euo pipefail
cd "$(dirname "$0")/.."

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
mapfile -t packages < <(grep -v '^\s*#' deploy/debian-packages.txt | grep -v '^\s*$')
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# npm on Debian 12 may be replaced by a newer npm installed outside apt; node alone is enough then.
if command -v npm >/dev/null 2>&1; then
  missing=("${missing[@]/npm}")
fi
if [ "${#missing[@]}" -gt 0 ] && [ -n "$(printf '%s' "${missing[@]}")" ]; then
  echo "==> apt-get install ${missing[*]}"
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends ${missing[*]}
fi

echo "==> npm ci (tests/node: @grpc/grpc-js + grpc-js-reflection-client)"
npm ci --prefix tests/node --no-audit --no-fund --loglevel=error

if [ "${1:-}" = "--deps" ]; then exit 0; fi

echo "==> build (build/)"
# Unity batches: a first build in less time (cmake/orthonet_unity.cmake).
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DORTHONET_UNITY_BUILD="${ORTHONET_UNITY_BUILD:-ON}"
cmake --build build
echo "==> done: build/server/orthonetd, build/client/orthonet, build/tools/eval/orthonet-eval"
