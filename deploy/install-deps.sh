#!/usr/bin/env bash
# Installs every Debian 12 package that building, testing and running wavequad need.
# Idempotent and non-interactive: packages already present are left as they are.
set -euo pipefail

# Build: compiler, CMake, and the -dev packages CMake finds by config target.
BUILD_PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libgrpc++-dev protobuf-compiler-grpc protobuf-compiler libprotobuf-dev
  libopenmesh-dev libeigen3-dev libsuitesparse-dev
  libdraco-dev libspdlog-dev libfmt-dev
  libhiredis-dev libpng-dev
  # CHOLMOD's supernodal factorization spends its time in BLAS: OpenBLAS
  # takes over libblas.so.3 through Debian's alternatives, twice as fast on the wave.
  libopenblas0-pthread
)
# Tests, fuzzing and benchmarks.
TEST_PACKAGES=(
  libgtest-dev libgmock-dev libbenchmark-dev
  clang-14 libclang-rt-14-dev
  redis-server openssl python3 python3-yaml
)

SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi

missing=()
for p in "${BUILD_PACKAGES[@]}" "${TEST_PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all packages present"
fi
