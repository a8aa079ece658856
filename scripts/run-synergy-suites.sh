#!/bin/sh
# Runs the synergy experiment suite as reported in docs/synergies.md and writes the reports to
# docs/synergy-report/<dataset>/ (Markdown + SVG only; models and metrics stay in $RUNS).
# usage: scripts/run-synergy-suites.sh BUILD_DIR [EPOCHS] [AE_EPOCHS]     (resumable)
#   env: RUNS (default /tmp/handretarget-synergy-runs), GLOVE (default ../shared/data/glove),
#        ONLY (which datasets: "real-random real-byfile synth5"),
#        MODELS (override the models a dataset runs, e.g. "transformer"), NO_REPORT=1 (skip the
#        final report pass, for parallel invocations), BEYOND=1 (also the -mse variants)
set -eu
BUILD=${1:?usage: run-synergy-suites.sh BUILD_DIR [EPOCHS] [AE_EPOCHS]}
EPOCHS=${2:-20}
AE_EPOCHS=${3:-15}
HERE=$(cd "$(dirname "$0")/.." && pwd)
RUNS=${RUNS:-/tmp/handretarget-synergy-runs}
GLOVE=${GLOVE:-$HERE/../shared/data/glove}
ONLY=${ONLY:-"real-random real-byfile synth5"}
TRAIN="$BUILD/apps/train/handretarget-train"
CFG="$HERE/configs/synergies"
mkdir -p "$RUNS"

# The paper's experiments, cheap and central ones first; BEYOND=1 adds the pca-loss/ae-latent
# variants with the plain MSE term (gamma = 1), which are not in the paper.
VARIANTS="sincos pca-output-?? euler-raw pca-loss-?? ae-latent-?? ae-latent-??-constraint"
[ -n "${BEYOND:-}" ] && VARIANTS="$VARIANTS pca-loss-??-mse ae-latent-??-mse"

suite() {  # name, title, models, then extra args
  name=$1; title=$2; all_models=$3; models=${MODELS:-$3}; shift 3
  for m in $models; do
    for v in $VARIANTS; do
      "$TRAIN" suite --configs "$CFG" --out "$RUNS/$name" --report "$HERE/docs/synergy-report/$name" \
        --only "$m-$v" --epochs "$EPOCHS" --ae-epochs "$AE_EPOCHS" --title "$title" "$@"
    done
  done
  [ -n "${NO_REPORT:-}" ] && return 0
  # Final pass: the report over every run that exists (trains nothing).
  only='*'; [ "$all_models" = fcnn ] && only='fcnn-*'
  "$TRAIN" suite --configs "$CFG" --out "$RUNS/$name" --report "$HERE/docs/synergy-report/$name" \
    --only "$only" --epochs "$EPOCHS" --ae-epochs "$AE_EPOCHS" --title "$title" --no-train "$@"
}

for d in $ONLY; do
  case $d in
    real-random)
      suite real-random "Synergies: real 3-finger recordings, random 80/20 split" "fcnn transformer" \
        --data "$GLOVE/hand_dataset_3_fingers.csv" ;;
    real-byfile)
      suite real-byfile "Synergies: real 3-finger recordings, by file (train 3_fingers, test 4 + 5)" fcnn \
        --data "$GLOVE/hand_dataset_3_fingers.csv" --test-data "$GLOVE/hand_dataset_4.csv" "$GLOVE/hand_dataset_5.csv" ;;
    synth5)
      [ -f "$RUNS/synth5.csv" ] || "$TRAIN" synth --fingers 5 --rows 8000 --seed 1 --out "$RUNS/synth5.csv"
      suite synth5 "Synergies: synthetic 5-finger data (8000 rows, seed 1), random split" fcnn \
        --data "$RUNS/synth5.csv" ;;
  esac
done
