#!/usr/bin/env bash
# Installs the Debian 12 packages handretarget builds and tests with (with the MinGW-w64 cross
# compiler, Wine and zip for the Windows build, scripts/test-windows.sh), and the npm packages of
# tests/onnx, of the viewer page (apps/predict/viewer: bundled at build time, tested in chromium)
# and of the Unity package's checks (tests/unity-package: Ajv).
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends \
  build-essential cmake ninja-build clang libclang-rt-14-dev \
  libeigen3-dev nlohmann-json3-dev libfccp-dev catch2 libbenchmark-dev libasio-dev libcli11-dev \
  mono-mcs mono-runtime libmono-system-numerics-vectors4.0-cil nunit-console libnunit-cil-dev \
  python3-onnx libcpp-httplib-dev chromium jq ccache \
  g++-mingw-w64-x86-64-posix mingw-w64-tools wine wine64 zip unzip >/dev/null
# tests/onnx: ONNX Runtime from npm, pinned by tests/onnx/package-lock.json. Its CPU binaries ship
# inside the package; ONNXRUNTIME_NODE_INSTALL=skip stops its post-install step from fetching
# anything else. Node from Debian only when the machine has none.
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  $SUDO apt-get install -y -qq --no-install-recommends nodejs npm >/dev/null
fi
(cd "$(dirname "$0")/../tests/onnx" && ONNXRUNTIME_NODE_INSTALL=skip npm ci --no-audit --no-fund --loglevel=error)
# The viewer page: three.js, onnxruntime-web and esbuild (the build bundles them), puppeteer-core
# (the browser test drives Debian's chromium; the full puppeteer package would download its own),
# pinned by apps/predict/viewer/package-lock.json.
(cd "$(dirname "$0")/../apps/predict/viewer" && npm ci --no-audit --no-fund --loglevel=error)
# The Unity package's checks: Ajv validates package.json and the .asmdef files
# (tests/unity-package/check_package.mjs), pinned by tests/unity-package/package-lock.json.
(cd "$(dirname "$0")/../tests/unity-package" && npm ci --no-audit --no-fund --loglevel=error)
# tests/rigs: Ajv for the rig files' schema (tests/rigs/check_rigs.mjs) and the WebXR input
# profiles' generic hand, whose left.glb / right.glb the webxr-generic-hand rigs are read from
# (rig --from; tests/rig/rig_test.cpp compares), pinned by tests/rigs/package-lock.json.
(cd "$(dirname "$0")/../tests/rigs" && npm ci --no-audit --no-fund --loglevel=error)
