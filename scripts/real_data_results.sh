#!/usr/bin/env bash
# Reproduces the real-data figures of docs/results.md (issue: foundation, transformer/context):
# the published FCNN and Transformer on hand_dataset_3_fingers.csv, random split, and the
# temporal-context study (context 1, 4, 8; random and by-file splits).
#   scripts/real_data_results.sh [OUT_DIR] [GROUP...]    groups: main context anchor (default: all)
# "anchor" repeats the PyTorch reference's set-up (../shared/anchors/README.md: published
# protocol, 30 epochs, seeds 0-2) with ours and, when Debian's python3-torch is installed, with it.
# Env: BIN (default build/apps/train), DATA (default ../shared/data/glove),
#      EPOCHS_MAIN (300), EPOCHS_CONTEXT (60), ANCHOR_SEEDS ("0 1 2"; docs/results.md used 0-7).
#      Runs whose metrics exist are skipped (resumable).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-build/results}"; shift || true
GROUPS_="${*:-main context anchor}"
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
          # Every row of the other recordings through the saved model: the same figures plus
          # the geodesic error and smoothness (runs from before those metrics lack them).
          [ -f "$OUT/eval-ctx-$model-byfile-T$t.json" ] ||
            "$BIN/handretarget-train" eval --model "$OUT/ctx-$model-byfile-T$t.hrm" --data "${OTHERS[@]}" \
                --metrics "$OUT/eval-ctx-$model-byfile-T$t.json" > /dev/null
        done
      done
      ;;
    anchor)
      for model in fcnn transformer; do
        for seed in ${ANCHOR_SEEDS:-0 1 2}; do
          run "anchor-$model-s$seed" --config "configs/$model-published.json" --data "$MAIN" \
              --epochs 30 --seed "$seed"
          if [ -x /usr/bin/python3 ] && /usr/bin/python3 -c "import torch" 2>/dev/null &&
             [ ! -f "$OUT/torch-$model-s$seed.json" ]; then
            echo "== torch-$model-s$seed"
            LD_LIBRARY_PATH=/usr/lib/x86_64-linux-gnu/openblas-pthread OPENBLAS_NUM_THREADS=1 \
              /usr/bin/python3 ../shared/anchors/torch_reference.py --model "$model" --train "$MAIN" \
              --epochs 30 --threads 2 --seed "$seed" --json "$OUT/torch-$model-s$seed.json" >/dev/null
          fi
        done
      done
      ;;
    *) echo "unknown group '$g' (main, context, anchor)" >&2; exit 2 ;;
  esac
done
echo "metrics in $OUT/*.json"
