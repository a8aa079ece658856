#!/usr/bin/env bash
# Checks dist/handretarget-<version>-windows-x64.zip (scripts/package-windows.sh): it unpacks,
# holds what the README promises, its .exe files import only Windows' own DLLs, and the unpacked
# programs run under Wine from the unpacked folder: synth, train, then predict info on that model.
set -euo pipefail
cd "$(dirname "$0")/.."
version=$(sed -n 's/^project(handretarget VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)
name="handretarget-$version-windows-x64"
zip="$PWD/dist/$name.zip"
[ -f "$zip" ] || { echo "check-windows-package: $zip is missing (run scripts/package-windows.sh)"; exit 1; }
export WINEPREFIX="${WINEPREFIX:-$PWD/build-windows/wine-prefix}" WINEDEBUG=-all WINEDLLOVERRIDES="mscoree,mshtml="
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
unzip -q "$zip" -d "$work"
dir="$work/$name"
for f in handretarget-train.exe handretarget-predict.exe README.txt configs/fcnn.json configs/fcnn-rot6d-geodesic.json \
         unity/README.md "unity/com.handretarget-$version.tgz" LICENSES/README.txt LICENSES/eigen3.txt LICENSES/nlohmann-json.txt \
         LICENSES/fast-cpp-csv-parser.txt LICENSES/asio.txt LICENSES/cli11.txt LICENSES/gcc-runtime-libstdc++-libgcc.txt \
         LICENSES/mingw-w64-runtime-winpthreads.txt LICENSES/MPL-2.0.txt LICENSES/GPL-3.txt; do
  [ -s "$dir/$f" ] || { echo "check-windows-package: $f is missing from the zip"; exit 1; }
done
# The Unity package: Unity's tarball layout (package/), its manifest at the project's version.
tar -xzf "$dir/unity/com.handretarget-$version.tgz" -C "$work" package/package.json package/Runtime/Components/HandRetargetLocal.cs
grep -q "\"version\": \"$version\"" "$work/package/package.json" || {
  echo "check-windows-package: unity/com.handretarget-$version.tgz: package.json is not version $version"; exit 1; }
for exe in "$dir"/*.exe; do
  dlls=$(x86_64-w64-mingw32-objdump -p "$exe" | sed -n 's/^\s*DLL Name: //p' | tr 'A-Z' 'a-z' | sort -u | tr '\n' ' ')
  for d in $dlls; do
    case $d in
      kernel32.dll|msvcrt.dll|shell32.dll|user32.dll|advapi32.dll|ws2_32.dll|mswsock.dll) ;;
      *) echo "check-windows-package: $(basename "$exe") needs $d, which Windows does not have"; exit 1 ;;
    esac
  done
  echo "$(basename "$exe"): imports $dlls"
done
# Run from the unpacked folder, with relative paths, as the README's PowerShell lines do.
cd "$dir"
wine ./handretarget-train.exe synth --fingers 5 --rows 600 --seed 1 --out synth.csv
wine ./handretarget-train.exe --config 'configs\fcnn-rot6d-geodesic.json' --data synth.csv --out hand.hrm --epochs 1 --quiet >/dev/null
info=$(wine ./handretarget-predict.exe info --model hand.hrm | tr -d '\r')
echo "$info" | head -3
echo "$info" | grep -q "TIMRP: 5 fingers, 45 angles; reply 180 bytes" || { echo "check-windows-package: unexpected info output"; exit 1; }
echo "check-windows-package: $name.zip unpacks and its programs run"
