#!/usr/bin/env bash
# Installs every Debian package IntMan needs to build, run and test.
set -euo pipefail
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends \
  build-essential cmake ninja-build pkg-config git \
  sumo sumo-tools \
  coinor-libipopt-dev coinor-libcbc-dev libeigen3-dev \
  libcli11-dev nlohmann-json3-dev libtomlplusplus-dev libspdlog-dev libfmt-dev \
  libpugixml-dev libfccp-dev libopencv-dev ffmpeg \
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev gnuplot-nox \
  libopenmpi-dev openmpi-bin libpcap-dev gcc-avr avr-libc binutils-avr \
  libgtest-dev libgmock-dev libbenchmark-dev \
  clang-format jq python3 time universal-ctags \
  pybind11-dev python3-dev python3-numpy python3-pytest python3-pandas \
  python3-torch python3-matplotlib \
  libtorch-dev zlib1g-dev libopenblas0-serial
# libopenblas0-serial is for intman-train alone (its RPATH, training/CMakeLists.txt).
# Installing it makes it the system's libblas.so.3 when the choice is automatic;
# keep the reference BLAS there, on which Ipopt's figures were measured. A
# choice made by hand (manual mode) is left alone.
arch=$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || gcc -dumpmachine)
for lib in blas/libblas.so.3 lapack/liblapack.so.3; do
  name=$(basename "$lib")-$arch
  ref=/usr/lib/$arch/$lib
  if [ -e "$ref" ] && update-alternatives --query "$name" 2>/dev/null | grep -q '^Status: auto'; then
    $SUDO update-alternatives --set "$name" "$ref" >/dev/null
  fi
done
