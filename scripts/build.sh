#!/usr/bin/env bash
# Configures and builds handretarget (Release) into ./build, or into $1 with extra CMake flags.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${1:-build}"
shift || true
# HANDRETARGET_WERROR=ON in the environment (CI's Release stage) makes warnings errors.
# ccache when installed (scripts/ccache.sh).
source scripts/ccache.sh
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DHANDRETARGET_WERROR="${HANDRETARGET_WERROR:-OFF}" \
  "${ccache_flags[@]}" "$@" >/dev/null
cmake --build "$BUILD_DIR" -j"$(nproc)"
