#!/usr/bin/env bash
# The smoothing figures of docs/prediction.md: a model's predictions on the real
# recordings it was not trained on, without and with the One Euro filter at several settings;
# jitter, lag and geodesic error per setting (scripts/smoothing_study.mjs, node), beside the recorded
# data's own jitter. The recordings have no TimeStamp column: csv --smooth runs on the 20 Hz clock.
#   scripts/smoothing_study.sh MODEL.hrm [OUT_DIR]
# Env: BIN (build/apps/predict), DATA (../shared/data/glove), SETTINGS (MIN_CUTOFF,BETA list).
set -euo pipefail
cd "$(dirname "$0")/.."
MODEL="$1"
OUT="${2:-build/smoothing}"
BIN="${BIN:-build/apps/predict}"
DATA="${DATA:-../shared/data/glove}"
SETTINGS="${SETTINGS:-0.5,0 1,0 2,0 4,0 0.5,0.3 1,0.3 2,0.3 1,1 2,1}"
mkdir -p "$OUT"
echo "| file | jitter (deg/frame^3) | lag (ms) | geodesic error (deg) |"
echo "|---|---|---|---|"
for name in hand_dataset_4 hand_dataset_5; do
  files=("$OUT/$name.off.csv")
  "$BIN/handretarget-predict" csv --model "$MODEL" --in "$DATA/$name.csv" --out "$OUT/$name.off.csv" > /dev/null
  for s in $SETTINGS; do
    f="$OUT/$name.smooth-$s.csv"
    "$BIN/handretarget-predict" csv --model "$MODEL" --in "$DATA/$name.csv" --out "$f" --smooth "$s" > /dev/null
    files+=("$f")
  done
  node scripts/smoothing_study.mjs "$DATA/$name.csv" "${files[@]}"
done
