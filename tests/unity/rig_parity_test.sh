#!/usr/bin/env bash
# HandRetargetRig (C#, under Mono) against `handretarget-predict retarget` for every shipped rig,
# both hands: mode samples on data/sample-5f.csv (both output forms, and the cost of Apply) and
# data/sample-3f.csv; mode real on ../shared/data/glove/hand_dataset_4.csv (SKIPPED, exit 77, if
# absent). One Mono run checks every file.
# usage: rig_parity_test.sh MODE PREDICT_BIN WORK_DIR SOURCE_DIR [GLOVE_DATA_DIR]   MODE: samples | real
# Exit 77 with "SKIPPED: ..." when mcs or mono is missing.
set -euo pipefail
MODE=$1 PREDICT=$2 WORK=$3 SRC=$4 GLOVE=${5:-}
for tool in mcs mono; do
  if ! command -v "$tool" >/dev/null; then
    echo "SKIPPED: $tool not found (Debian: apt-get install mono-mcs mono-runtime)"
    exit 77
  fi
done
rm -rf "$WORK" && mkdir -p "$WORK" && cd "$WORK"
mcs -warn:4 -warnaserror -optimize+ -out:RigParity.exe "$SRC/tests/unity/RigParity.cs" \
  "$SRC/apps/unity/Runtime/HandRetargetRig.cs" "$SRC/apps/unity/Runtime/StrictJson.cs"
if [ "$MODE" = real ]; then
  real="$GLOVE/hand_dataset_4.csv"
  if [ ! -f "$real" ]; then echo "SKIPPED: $real not found"; exit 77; fi
  runs=("$real root")
  time=()
else
  runs=("$SRC/data/sample-5f.csv root" "$SRC/data/sample-5f.csv local" "$SRC/data/sample-3f.csv root")
  time=(--time)
fi
args=()
n=0
for run in "${runs[@]}"; do
  input=${run% *} form=${run##* }
  for kind in openxr xr-hands webxr-generic-hand vrm1; do
    for side in left right; do
      flag=() && [ "$form" = local ] && flag=(--local)
      n=$((n + 1))
      "$PREDICT" retarget --rig "$kind" --side "$side" "${flag[@]}" --in "$input" --out "poses-$n.csv" >/dev/null
      args+=("$SRC/rigs/$kind-$side.json" "$input" "poses-$n.csv")
    done
  done
done
exec mono RigParity.exe "${time[@]}" "${args[@]}"
