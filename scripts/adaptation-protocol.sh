#!/usr/bin/env bash
# The adaptation protocol of docs/adaptation.md, leave one session out, on the four shared
# recordings: each session in turn is the new one; its base model is trained once on the other
# three (hand_dataset_2_no_abduction.csv through --missing-abduction 0.5) and reused by every
# variant. The new session's first 20 % of rows, first 1 minute (1,200 rows at 20 Hz) and first
# 2 minutes (2,400 rows) adapt; every remaining row of the session evaluates. Per row of
# OUT/VARIANT/results.csv: session, adaptation set, seed, the base's and the adapted model's
# geodesic error, per-finger geodesic error and fingertip mm on the remaining rows, and the CPU
# seconds of the fine-tuning (user + system).
#   scripts/adaptation-protocol.sh [OUT_DIR] [VARIANT [finetune options ...]]
# VARIANT (default "defaults") names the run directory; the options after it go to every
# `finetune` call (none: the defaults of `finetune`); an option @others stands for the base's
# three recordings (e.g. `--base-data @others`). Then
#   node scripts/adaptation_protocol_table.mjs OUT/VARIANT/results.csv
# prints the table. Env: BIN (build/apps/train), DATA (../shared/data/glove), EPOCHS (the bases,
# 40), SEEDS ("0 1 2", the fine-tuning seeds). Files that exist are reused (resumable); a variant's
# options are recorded in OUT/VARIANT/options.txt and must match on a rerun.
set -euo pipefail
cd "$(dirname "$0")/.."
: "${BIN:=build/apps/train}" "${DATA:=../shared/data/glove}" "${EPOCHS:=40}" "${SEEDS:=0 1 2}"
OUT="${1:-build/adaptation-protocol}"
VARIANT="${2:-defaults}"
shift $(($# > 2 ? 2 : $#))
FT_ARGS=("$@")
T="$BIN/handretarget-train"
SESSIONS="hand_dataset_2_no_abduction hand_dataset_3_fingers hand_dataset_4 hand_dataset_5"
for s in $SESSIONS; do
  [ -f "$DATA/$s.csv" ] || { echo "no $DATA/$s.csv: the real recordings are not here" >&2; exit 1; }
done
[ -x "$T" ] || { echo "no $T: build handretarget-train first" >&2; exit 1; }
mkdir -p "$OUT/bases" "$OUT/rows" "$OUT/$VARIANT"
if [ -f "$OUT/$VARIANT/options.txt" ] && [ "$(cat "$OUT/$VARIANT/options.txt")" != "${FT_ARGS[*]:-}" ]; then
  echo "$OUT/$VARIANT was run with options '$(cat "$OUT/$VARIANT/options.txt")', not '${FT_ARGS[*]:-}': use another VARIANT name" >&2
  exit 1
fi
echo "${FT_ARGS[*]:-}" > "$OUT/$VARIANT/options.txt"
MA=(--missing-abduction 0.5)

# rows FILE FIRST COUNT OUT: the header and data rows FIRST..FIRST+COUNT-1 (1-based) of FILE.
rows() { awk -v a="$2" -v n="$3" 'NR == 1 || (NR - 1 >= a && NR - 1 < a + n)' "$1" > "$4"; }
# cpu OUT CMD...: runs CMD, its output to OUT.log; prints user + system seconds.
cpu() { /usr/bin/time -f "%U %S" -o "$1.time" "${@:2}" > "$1.log" 2>&1 || { cat "$1.log" >&2; exit 1; }
        awk '{printf "%.2f", $1 + $2}' "$1.time"; }

results="$OUT/$VARIANT/results.csv"
echo "session,adapt,adapt_rows,rest_rows,seed,base_eval,tuned_eval,finetune_cpu_s,base_cpu_s" > "$results"
for s in $SESSIONS; do
  others=()
  for o in $SESSIONS; do [ "$o" = "$s" ] || others+=("$DATA/$o.csv"); done
  base="$OUT/bases/without-$s.hrm"
  [ -f "$base" ] || cpu "$OUT/bases/without-$s" "$T" train --config configs/fcnn.json --data "${others[@]}" \
      --epochs "$EPOCHS" --out "$base" --quiet "${MA[@]}" > "$OUT/bases/without-$s.cpu"
  args=()
  for a in "${FT_ARGS[@]}"; do if [ "$a" = "@others" ]; then args+=("${others[@]}"); else args+=("$a"); fi; done
  n=$(($(wc -l < "$DATA/$s.csv") - 1))
  for adapt in first20 1min 2min; do
    case $adapt in first20) k=$(((n + 4) / 5));; 1min) k=1200;; 2min) k=2400;; esac
    pre="$OUT/rows/$s.$adapt"
    [ -f "$pre.adapt.csv" ] || rows "$DATA/$s.csv" 1 "$k" "$pre.adapt.csv"
    [ -f "$pre.rest.csv" ] || rows "$DATA/$s.csv" $((k + 1)) $((n - k)) "$pre.rest.csv"
    be="$OUT/bases/without-$s.$adapt.eval.json"
    [ -f "$be" ] || "$T" eval --model "$base" --data "$pre.rest.csv" --metrics "$be" "${MA[@]}" > /dev/null
    for seed in $SEEDS; do
      tuned="$OUT/$VARIANT/$s.$adapt.seed$seed"
      [ -f "$tuned.hrm" ] || cpu "$tuned" "$T" finetune --model "$base" --data "$pre.adapt.csv" --out "$tuned.hrm" \
          --seed "$seed" --metrics "$tuned.finetune.json" --quiet "${MA[@]}" "${args[@]}" > "$tuned.cpu"
      [ -f "$tuned.eval.json" ] || "$T" eval --model "$tuned.hrm" --data "$pre.rest.csv" --metrics "$tuned.eval.json" \
          "${MA[@]}" > /dev/null
      echo "$s,$adapt,$k,$((n - k)),$seed,$be,$tuned.eval.json,$(cat "$tuned.cpu"),$(cat "$OUT/bases/without-$s.cpu")" >> "$results"
    done
  done
done
node scripts/adaptation_protocol_table.mjs "$results"
