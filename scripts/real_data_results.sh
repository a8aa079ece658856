#!/usr/bin/env bash
# Reproduces the real-data figures of docs/results.md (issue: foundation, transformer/context):
# the published FCNN and Transformer on hand_dataset_3_fingers.csv, random split, and the
# temporal-context study (context 1, 4, 8; random and by-file splits).
#   scripts/real_data_results.sh [OUT_DIR] [GROUP...]    groups: main context (default: both)
# Env: BIN (default build/apps/train), DATA (default ../shared/data/glove),
#      EPOCHS_MAIN (300), EPOCHS_CONTEXT (60). Runs whose metrics exist are skipped (resumable).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-build/results}"; shift || true
GROUPS_="${*:-main context}"
BIN="${BIN:-build/apps/train}"
DATA="${DATA:-../shared/data/glove}"
EPOCHS_MAIN="${EPOCHS_MAIN:-300}"
EPOCHS_CONTEXT="${EPOCHS_CONTEXT:-60}"
[ -f "$DATA/hand_dataset_3_fingers.csv" ] || { echo "no $DATA/hand_dataset_3_fingers.csv: the real recordings are not here" >&2; exit 1; }
mkdir -p "$OUT"
run() {  # name, then handretarget-train arguments
  local name="$1"; shift
  if [ -f "$OUT/$name.json" ]; then echo "== $name: done already"; return; fi
  echo "== $name"
  "$BIN/handretarget-train" "$@" --out "$OUT/$name.hrm" --metrics "$OUT/$name.json.tmp" \
      --plots "$OUT/$name-plots" --quiet
  mv "$OUT/$name.json.tmp" "$OUT/$name.json"
}
MAIN="$DATA/hand_dataset_3_fingers.csv"
OTHERS=("$DATA/hand_dataset_4.csv" "$DATA/hand_dataset_5.csv")
for g in $GROUPS_; do
  case "$g" in
    main)
      run fcnn-validation --config configs/fcnn.json --data "$MAIN" --epochs "$EPOCHS_MAIN"
      run fcnn-published --config configs/fcnn-published.json --data "$MAIN" --epochs "$EPOCHS_MAIN"
      run transformer-validation --config configs/transformer.json --data "$MAIN" --epochs "$EPOCHS_MAIN"
      ;;
    context)
      for model in fcnn transformer; do
        for t in 1 4 8; do
          run "ctx-$model-random-T$t" --config "configs/$model.json" --data "$MAIN" \
              --context "$t" --epochs "$EPOCHS_CONTEXT"
          run "ctx-$model-byfile-T$t" --config "configs/$model.json" --data "$MAIN" \
              --test-data "${OTHERS[@]}" --context "$t" --epochs "$EPOCHS_CONTEXT"
        done
      done
      ;;
    *) echo "unknown group '$g' (main, context)" >&2; exit 2 ;;
  esac
done
echo "metrics in $OUT/*.json"
