#!/usr/bin/env bash
# A fine-tuning study, and the base model docs/prediction.md's smoothing figures use: a base FCNN trained on
# hand_dataset_3_fingers.csv; for each of hand_dataset_4.csv and hand_dataset_5.csv the first 20%
# of its rows (time order) adapt, the remaining 80% test: the base model, the base fine-tuned on
# the 20%, a model trained from scratch on the 20%, and one trained on the base data plus the 20%.
# Then the error against minutes of new data: fine-tuned on the first 0.25, 0.5, 1 and 1.5 minutes
# (20 Hz rows), tested on the last 35% of the file (what 1.5 minutes leave of hand_dataset_5), as a
# table and an SVG plot.
#   scripts/adaptation_study.sh [OUT_DIR]
# Env: BIN (build/apps/train), DATA (../shared/data/glove), EPOCHS (base and scratch runs, 40),
#      FT_EPOCHS (fine-tuning, 30). Runs whose files exist are skipped (resumable).
set -euo pipefail
cd "$(dirname "$0")/.."
: "${BIN:=build/apps/train}" "${DATA:=../shared/data/glove}" "${EPOCHS:=40}" "${FT_EPOCHS:=30}"
OUT="${1:-build/adaptation}" T="$BIN/handretarget-train" BASE_DATA="$DATA/hand_dataset_3_fingers.csv"
[ -f "$BASE_DATA" ] || { echo "no $BASE_DATA: the real recordings are not here" >&2; exit 1; }
mkdir -p "$OUT"

# rows FILE FIRST COUNT OUT: the header and data rows FIRST..FIRST+COUNT-1 (1-based) of FILE.
rows() { awk -v a="$2" -v n="$3" 'NR == 1 || (NR - 1 >= a && NR - 1 < a + n)' "$1" > "$4"; }
# field FILE KEY: a number of a metrics JSON file, printed as the former Python one-liner did
# (a float as Python's repr, "1e-05" not "0.00001"), so the CSV and table below are unchanged by
# the port to node. JSON.parse cannot tell 5.0 from 5: a whole number prints as 5, where Python
# printed 5.0 for a float; geodesic and MAE figures are never whole in practice.
field() {
  node --input-type=module -e '
    import fs from "node:fs";
    import { repr } from "./scripts/number_format.mjs";
    const [file, key] = process.argv.slice(1);
    const v = JSON.parse(fs.readFileSync(file, "utf8"))[key];
    if (typeof v !== "number") { console.error(`error: ${file}: "${key}" is ${JSON.stringify(v)}, not a number`); process.exit(1); }
    console.log(Number.isInteger(v) ? String(v) : repr(v));' "$1" "$2"
}
geod() { field "$1" geod_deg; }
mae() { field "$1" mae_deg; }
cpu() { /usr/bin/time -f "%U %S" -o "$1.time" "${@:2}" > "$1.log"; awk '{printf "%.1f", $1 + $2}' "$1.time"; }

[ -f "$OUT/base.hrm" ] || cpu "$OUT/base" "$T" train --config configs/fcnn.json --data "$BASE_DATA" --epochs "$EPOCHS" \
    --out "$OUT/base.hrm" --quiet > "$OUT/base.cpu"
echo "base model: $(cat "$OUT/base.cpu" 2>/dev/null) s CPU"

table="$OUT/table.md"
echo "| new recording | model | geodesic on the 80% (deg) | MAE (deg) | vs base | CPU s |" > "$table"
echo "|---|---|---|---|---|---|" >> "$table"
for name in hand_dataset_4 hand_dataset_5; do
  f="$DATA/$name.csv"
  n=$(($(wc -l < "$f") - 1))
  k=$(((n + 4) / 5))  # the first 20%, rounded up
  rows "$f" 1 "$k" "$OUT/$name.first20.csv"
  rows "$f" $((k + 1)) $((n - k)) "$OUT/$name.rest80.csv"
  [ -f "$OUT/$name.tuned.hrm" ] || cpu "$OUT/$name.tuned" "$T" finetune --model "$OUT/base.hrm" --data "$OUT/$name.first20.csv" \
      --out "$OUT/$name.tuned.hrm" --epochs "$FT_EPOCHS" > "$OUT/$name.tuned.cpu"
  [ -f "$OUT/$name.scratch.hrm" ] || cpu "$OUT/$name.scratch" "$T" train --config configs/fcnn.json --data "$OUT/$name.first20.csv" \
      --epochs "$EPOCHS" --out "$OUT/$name.scratch.hrm" --quiet > "$OUT/$name.scratch.cpu"
  [ -f "$OUT/$name.both.hrm" ] || cpu "$OUT/$name.both" "$T" train --config configs/fcnn.json --data "$BASE_DATA" \
      "$OUT/$name.first20.csv" --epochs "$EPOCHS" --out "$OUT/$name.both.hrm" --quiet > "$OUT/$name.both.cpu"
  b=""
  for m in base tuned scratch both; do
    model="$OUT/$name.$m.hrm"; [ "$m" = base ] && model="$OUT/base.hrm"
    [ -f "$OUT/$name.$m.eval.json" ] || "$T" eval --model "$model" --data "$OUT/$name.rest80.csv" \
        --metrics "$OUT/$name.$m.eval.json" > /dev/null
    g=$(geod "$OUT/$name.$m.eval.json")
    [ "$m" = base ] && b=$g
    label=$(case $m in base) echo "base (hand_dataset_3 only)";; tuned) echo "base fine-tuned on the 20%";;
            scratch) echo "trained from scratch on the 20%";; both) echo "trained on hand_dataset_3 + the 20%";; esac)
    c=$( [ "$m" = base ] && cat "$OUT/base.cpu" || cat "$OUT/$name.$m.cpu")
    printf "| %s | %s | %.3f | %.3f | %.2fx | %s |\n" "$name" "$label" "$g" "$(mae "$OUT/$name.$m.eval.json")" \
        "$(echo "$g $b" | awk '{print $1 / $2}')" "$c" >> "$table"
  done
done
cat "$table"

# Error against minutes of new data: test on the last 35% of each file.
curve="$OUT/curve.csv"
echo "minutes,hand_dataset_4 fine-tuned,hand_dataset_5 fine-tuned,hand_dataset_4 base,hand_dataset_5 base" > "$curve"
for minutes in 0.25 0.5 1 1.5; do
  line="$minutes"
  base_cols=""
  for name in hand_dataset_4 hand_dataset_5; do
    f="$DATA/$name.csv"
    n=$(($(wc -l < "$f") - 1))
    t=$((n * 35 / 100))
    rows "$f" $((n - t + 1)) "$t" "$OUT/$name.last35.csv"
    k=$(awk -v m="$minutes" 'BEGIN { printf "%d", m * 60 * 20 }')
    [ "$k" -le $((n - t)) ] || { echo "$name: $minutes min does not fit before the last 35%" >&2; exit 1; }
    rows "$f" 1 "$k" "$OUT/$name.first${minutes}min.csv"
    [ -f "$OUT/$name.${minutes}min.hrm" ] || cpu "$OUT/$name.${minutes}min" "$T" finetune --model "$OUT/base.hrm" \
        --data "$OUT/$name.first${minutes}min.csv" --out "$OUT/$name.${minutes}min.hrm" --epochs "$FT_EPOCHS" \
        > "$OUT/$name.${minutes}min.cpu"
    [ -f "$OUT/$name.${minutes}min.eval.json" ] || "$T" eval --model "$OUT/$name.${minutes}min.hrm" \
        --data "$OUT/$name.last35.csv" --metrics "$OUT/$name.${minutes}min.eval.json" > /dev/null
    [ -f "$OUT/$name.base35.eval.json" ] || "$T" eval --model "$OUT/base.hrm" --data "$OUT/$name.last35.csv" \
        --metrics "$OUT/$name.base35.eval.json" > /dev/null
    line="$line,$(geod "$OUT/$name.${minutes}min.eval.json")"
    base_cols="$base_cols,$(geod "$OUT/$name.base35.eval.json")"
  done
  echo "$line$base_cols" >> "$curve"
done
cat "$curve"
"$T" plot --table "$curve" --out "$OUT/adaptation_minutes.svg" \
    --title "Fine-tuning: geodesic error on the last 35% against minutes of new data" \
    --x-label "minutes of new data (20 Hz rows)" --y-label "mean geodesic error (deg)"
echo "wrote $table, $curve and $OUT/adaptation_minutes.svg"
