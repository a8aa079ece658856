#!/usr/bin/env bash
# Windows: cross-builds handretarget with MinGW-w64 into build-windows/ and runs the ctest suite
# under Wine (Catch2 tests, server tests against handretarget-predict.exe, the app tests), plus
# tests/windows/cross_platform.sh, which needs the Linux apps (built into build/ if they are
# missing). Extra arguments go to ctest. docs/windows.md.
#   HANDRETARGET_TEST_SET=all (default)  every test file
#   HANDRETARGET_TEST_SET=platform       the tests of platform code only
#                                        (tests/windows/platform_tests.cmake; CI's Windows stage)
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)

# What this needs, installed only if missing (scripts/install-deps.sh installs all of it too).
need=()
for p in g++-mingw-w64-x86-64-posix mingw-w64-tools wine wine64 cmake ninja-build build-essential \
         libeigen3-dev nlohmann-json3-dev libfccp-dev catch2 libasio-dev libcli11-dev zip unzip; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "test-windows: installing ${need[*]}"
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

# One Wine prefix per build directory, created once (~30 s). The null graphics driver gives
# consoles a window without an X server, which GenerateConsoleCtrlEvent needs (the server tests'
# Ctrl+C); mscoree/mshtml off: no Mono or Gecko install prompt.
export WINEPREFIX="$PWD/build-windows/wine-prefix" WINEDEBUG=-all WINEDLLOVERRIDES="mscoree,mshtml="
mkdir -p build-windows
if [ ! -f "$WINEPREFIX/.handretarget-ready" ]; then
  echo "test-windows: creating the Wine prefix $WINEPREFIX"
  rm -rf "$WINEPREFIX"
  wineboot -i >/dev/null 2>&1
  wine reg add 'HKCU\Software\Wine\Drivers' /v Graphics /d null /f >/dev/null 2>&1
  wineserver -w
  touch "$WINEPREFIX/.handretarget-ready"
fi
# A program that crashes under Wine starts winedbg, which waits for ever (seen here: two crashed
# tests held ctest until it was killed); without the automatic debugger the crash is a failed test.
wine reg add 'HKLM\Software\Microsoft\Windows NT\CurrentVersion\AeDebug' /v Auto /t REG_SZ /d 0 /f >/dev/null 2>&1
# A persistent wineserver: each of the few hundred test processes then starts in ~0.3 s, not ~5 s.
# One left running for this prefix by an earlier run (or a build) would make `-p` fail: end it.
wineserver -k >/dev/null 2>&1 || true
wineserver -p
trap 'wineserver -k >/dev/null 2>&1 || true' EXIT
# Wine's own services (services.exe, winedevice.exe, rpcss.exe, ...) start with the first Wine
# process and then live as long as the persistent wineserver. Started by the build's test
# discovery or by a test, they would inherit that step's output pipe and keep it waiting for
# end-of-file for ever (seen here: the build hung 8 minutes). Start them now, on /dev/null.
wine cmd /c exit </dev/null >/dev/null 2>&1

source scripts/ccache.sh
cmake -S . -B build-windows -G Ninja -DCMAKE_TOOLCHAIN_FILE=cmake/mingw-w64-x86_64.cmake -DCMAKE_BUILD_TYPE=Release \
  -DHANDRETARGET_BUILD_BENCH=OFF -DHANDRETARGET_LINUX_BUILD_DIR="$PWD/build" -DHANDRETARGET_PCH=ON \
  -DHANDRETARGET_TEST_SET="${HANDRETARGET_TEST_SET:-all}" "${ccache_flags[@]}" >/dev/null
echo "test-windows: test set ${HANDRETARGET_TEST_SET:-all}"
cmake --build build-windows -j"$(nproc)"
# The Linux apps for the cross-platform check (CI's first stage has built them already).
if [ ! -x build/apps/train/handretarget-train ] || [ ! -x build/apps/predict/handretarget-predict ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DHANDRETARGET_BUILD_BENCH=OFF "${ccache_flags[@]}" >/dev/null
fi
cmake --build build -j"$(nproc)" --target handretarget-train handretarget-predict
echo "test-windows: built in $(( $(date +%s) - start )) s"
# S10's 64 concurrent clients alone: beside another test at load average ~10, 5 to 20 of them
# waited over 3 s for a first reply under Wine (every socket wait is a request to the one
# wineserver); alone it passed every time (docs/windows.md).
s10='S10: 64 concurrent clients'
ctest --test-dir build-windows --output-on-failure -j"$(nproc)" -E "$s10" "$@"
ctest --test-dir build-windows --output-on-failure -R "$s10" "$@"
echo "test-windows: passed in $(( $(date +%s) - start )) s"
