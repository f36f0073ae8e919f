#!/usr/bin/env bash
# Installs every build and test dependency from Debian 12 packages (as root, or with sudo).
# Safe to run again: apt-get skips what is installed.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler grpc-proto libabsl-dev
  libcli11-dev nlohmann-json3-dev libspdlog-dev libsqlite3-dev libpq-dev postgresql libjemalloc-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libeigen3-dev libopencv-dev libyaml-cpp-dev
  prometheus-cpp-dev python3 python3-grpcio python3-protobuf python3-yaml python3-sklearn
  python3-dev pybind11-dev python3-pandas python3-pytest python3-matplotlib python3-venv
  python3-pip python3-setuptools python3-wheel
  libcpp-httplib-dev chromium chromium-driver python3-selenium
  graphviz gnuplot-nox clang libclang-rt-14-dev
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "installing: ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "all ${#packages[@]} packages present"
fi
