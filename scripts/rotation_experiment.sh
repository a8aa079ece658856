#!/usr/bin/env bash
# Reproduces the rotation-target table of docs/rotations.md: FCNN and Transformer x euler-sincos,
# rot6d, quat and rot6d with the geodesic loss, on the real recordings, random split and by-file
# split (train hand_dataset_3_fingers.csv; test every row of hand_dataset_4.csv + _5.csv), several
# seeds, best epoch on validation; then the PyTorch reference (shared/anchors/rot6d_reference.py)
# on the by-file split, and the Markdown table (scripts/rotation_table.mjs).
#
# Environment (defaults in brackets):
#   BUILD [build]            a Release build of this checkout (scripts/build.sh)
#   DATA  [../shared/data/glove]
#   OUT   [/tmp/rotation-experiment]  runs, model files and metrics; never inside the repo
#   EPOCHS [30]  SEEDS ["0 1 2"]  MODELS ["fcnn transformer"]  SPLITS ["files random"]
#   VARIANTS ["euler-sincos rot6d quat rot6d-geodesic"]
#   REFERENCE [1]  0 skips the PyTorch runs (they need python3-torch, see shared/anchors/README.md)
#   RUNS [1]       0 skips the handretarget runs (e.g. to run the reference in a second shell)
# A run whose metrics file exists is skipped, so an interrupted experiment resumes.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${BUILD:-build}"
DATA="${DATA:-../shared/data/glove}"
OUT="${OUT:-/tmp/rotation-experiment}"
EPOCHS="${EPOCHS:-30}"
SEEDS="${SEEDS:-0 1 2}"
MODELS="${MODELS:-fcnn transformer}"
SPLITS="${SPLITS:-files random}"
VARIANTS="${VARIANTS:-euler-sincos rot6d quat rot6d-geodesic}"
REFERENCE="${REFERENCE:-1}"
RUNS="${RUNS:-1}"
TRAIN_BIN="$BUILD/apps/train/handretarget-train"
[ -x "$TRAIN_BIN" ] || { echo "no $TRAIN_BIN: run scripts/build.sh first" >&2; exit 1; }
TRAIN_CSV="$DATA/hand_dataset_3_fingers.csv"
TEST_CSVS=("$DATA/hand_dataset_4.csv" "$DATA/hand_dataset_5.csv")
mkdir -p "$OUT/runs" "$OUT/ref"

# Seeds outermost (per model and split), so a run cut short still has complete paired seeds.
for model in $MODELS; do
  [ "$RUNS" = 1 ] || break
  for split in $SPLITS; do
    for seed in $SEEDS; do
      for variant in $VARIANTS; do
        config="configs/$model-$variant.json"
        [ "$variant" = euler-sincos ] && config="configs/$model.json"
        name="$model-$variant-$split-s$seed"
        [ -f "$OUT/runs/$name.json" ] && continue
        extra=()
        [ "$split" = files ] && extra=(--test-data "${TEST_CSVS[@]}")
        echo "== $name ($config, $EPOCHS epochs)"
        "$TRAIN_BIN" --config "$config" --data "$TRAIN_CSV" "${extra[@]}" --epochs "$EPOCHS" \
          --seed "$seed" --out "$OUT/runs/$name.hrm" --metrics "$OUT/runs/$name.tmp.json" --quiet \
          > "$OUT/runs/$name.log"
        grep -E "best epoch|MAE mean|geodesic mean" "$OUT/runs/$name.log" || true
        mv "$OUT/runs/$name.tmp.json" "$OUT/runs/$name.json"
      done
    done
  done
done

if [ "$REFERENCE" = 1 ]; then
  # The reference tests each --test file; one file holding both sessions' rows gives the same
  # pooled test set as ours (p95 and the worst joint over all rows), header written once.
  both="$OUT/ref/hand_dataset_4+5.csv"
  { cat "${TEST_CSVS[0]}"; tail -n +2 "${TEST_CSVS[1]}"; } > "$both"
  for model in $MODELS; do
    for seed in $SEEDS; do
      for target in euler-sincos rot6d quat; do
        name="$model-$target-files-s$seed"
        [ -f "$OUT/ref/$name.json" ] && continue
        echo "== reference $name"
        LD_LIBRARY_PATH=/usr/lib/x86_64-linux-gnu/openblas-pthread OPENBLAS_NUM_THREADS=1 \
          /usr/bin/python3 ../shared/anchors/rot6d_reference.py --model "$model" --target "$target" \
          --train "$TRAIN_CSV" --test "$both" --epochs "$EPOCHS" --threads 1 --seed "$seed" \
          --json "$OUT/ref/$name.tmp.json" > "$OUT/ref/$name.log"
        grep '^TEST' "$OUT/ref/$name.log" || true
        mv "$OUT/ref/$name.tmp.json" "$OUT/ref/$name.json"
      done
    done
  done
fi

node scripts/rotation_table.mjs "$OUT" | tee "$OUT/table.md"
