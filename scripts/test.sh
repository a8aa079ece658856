#!/usr/bin/env bash
# The README's test command: (re)builds ./build (Release) if needed and runs every test with
# ctest. Tests that need the real recordings in ../shared/data/glove/ report SKIPPED without them.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh build
ctest --test-dir build --output-on-failure -j"$(nproc)" "$@"
