#!/usr/bin/env bash
# Writes dist/handretarget-<version>-windows-x64.zip: the two .exe files (cross-built with
# MinGW-w64, runtime linked in), configs/, the Unity package as a tarball for Unity's Package
# Manager (scripts/package-unity.sh) with its README, a README for Windows users and the
# licence notices of everything linked into the programs. Builds build-windows/ if needed
# (scripts/test-windows.sh builds and tests it; scripts/check-windows-package.sh checks the zip).
set -euo pipefail
cd "$(dirname "$0")/.."
version=$(sed -n 's/^project(handretarget VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)
name="handretarget-$version-windows-x64"
source scripts/ccache.sh
cmake -S . -B build-windows -G Ninja -DCMAKE_TOOLCHAIN_FILE=cmake/mingw-w64-x86_64.cmake -DCMAKE_BUILD_TYPE=Release \
  -DHANDRETARGET_BUILD_BENCH=OFF "${ccache_flags[@]}" >/dev/null
cmake --build build-windows -j"$(nproc)" --target handretarget-train handretarget-predict

stage="dist/$name"
rm -rf "$stage" "dist/$name.zip"
mkdir -p "$stage/LICENSES"
cp build-windows/apps/train/handretarget-train.exe build-windows/apps/predict/handretarget-predict.exe "$stage/"
x86_64-w64-mingw32-strip "$stage"/*.exe
cp -r configs "$stage/configs"
scripts/package-unity.sh "$stage/unity" >/dev/null
cp apps/unity/README.md "$stage/unity/README.md"
sed "s/@VERSION@/$version/" packaging/windows/README.txt | sed 's/$/\r/' >"$stage/README.txt"

# What the programs contain: the header-only libraries compiled into them, and the MinGW-w64
# runtime linked statically (libstdc++ and libgcc under the GCC Runtime Library Exception;
# winpthreads and the C runtime start-up code of mingw-w64). Debian's copyright files, with the
# full licence texts they refer to.
notice() {  # file in LICENSES/, Debian package whose copyright it is
  cp "/usr/share/doc/$2/copyright" "$stage/LICENSES/$1"
}
notice eigen3.txt libeigen3-dev                       # MPL-2.0; per-file notices in it
notice nlohmann-json.txt nlohmann-json3-dev           # MIT
notice fast-cpp-csv-parser.txt libfccp-dev            # BSD-3-Clause
notice asio.txt libasio-dev                           # Boost Software License 1.0
notice cli11.txt libcli11-dev                          # BSD-3-Clause
notice gcc-runtime-libstdc++-libgcc.txt gcc-mingw-w64-base   # GPL-3 with the GCC Runtime Library Exception
notice mingw-w64-runtime-winpthreads.txt mingw-w64-x86-64-dev  # permissive, per file (winpthreads: MIT-style)
cp /usr/share/common-licenses/MPL-2.0 "$stage/LICENSES/MPL-2.0.txt"
cp /usr/share/common-licenses/GPL-3 "$stage/LICENSES/GPL-3.txt"
cat >"$stage/LICENSES/README.txt" <<'NOTE'
handretarget-train.exe and handretarget-predict.exe contain code from:
  Eigen (MPL-2.0, notices per file)      eigen3.txt, MPL-2.0.txt
  nlohmann/json (MIT)                    nlohmann-json.txt
  fast-cpp-csv-parser (BSD-3-Clause)     fast-cpp-csv-parser.txt
  Asio (Boost Software License 1.0)      asio.txt
  CLI11 (BSD-3-Clause)                   cli11.txt
  GCC's libstdc++ and libgcc (GPL-3 with the GCC Runtime Library Exception, which allows
    distributing programs compiled with them under any terms)  gcc-runtime-libstdc++-libgcc.txt, GPL-3.txt
  mingw-w64 runtime and winpthreads (permissive licences, listed per file; winpthreads MIT-style)
                                         mingw-w64-runtime-winpthreads.txt
The texts are the Debian packages' copyright files the build used.
NOTE
(cd dist && zip -q -r -X "$name.zip" "$name")
rm -rf "$stage"
echo "wrote dist/$name.zip ($(du -k "dist/$name.zip" | cut -f1) KiB)"
