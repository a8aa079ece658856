#!/usr/bin/env bash
# Configures and builds handretarget (Release) into ./build, or into $1 with extra CMake flags.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${1:-build}"
shift || true
# HANDRETARGET_WERROR=ON in the environment (CI's Release stage) makes warnings errors.
# ccache, when installed, serves objects an earlier build of the same source made; paths are
# taken relative to the checkout, so clones and worktrees in other folders share the cache.
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
fi
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DHANDRETARGET_WERROR="${HANDRETARGET_WERROR:-OFF}" \
  "${launcher[@]}" "$@" >/dev/null
cmake --build "$BUILD_DIR" -j"$(nproc)"
