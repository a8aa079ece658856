#!/usr/bin/env bash
# Installs the Debian 12 packages handretarget builds and tests with (the MinGW-w64 cross
# compiler, Wine and zip for the Windows build, scripts/test-windows.sh).
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends \
  build-essential cmake ninja-build clang libclang-rt-14-dev \
  libeigen3-dev nlohmann-json3-dev libfccp-dev catch2 libbenchmark-dev libasio-dev \
  mono-mcs mono-runtime \
  g++-mingw-w64-x86-64-posix mingw-w64-tools wine wine64 zip unzip >/dev/null
