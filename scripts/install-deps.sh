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
  clang-format jq python3 \
  libtorch-dev zlib1g-dev libopenblas0-serial
