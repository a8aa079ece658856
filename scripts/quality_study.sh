#!/usr/bin/env bash
# The quality levers, measured by file (docs/results.md, "Quality levers"): train the
# Transformer with 6D rotation targets on hand_dataset_3_fingers.csv, test on every row of
# hand_dataset_4.csv and of hand_dataset_5.csv (each file on its own, and both pooled), several
# seeds, one variant of the config per lever; then ensembles of the seeds of a variant (the
# chordal mean of `handretarget-train eval --model A B C`); then a Markdown table.
#
#   scripts/quality_study.sh            # every variant, then the table
#   TABLE_ONLY=1 scripts/quality_study.sh
#
# Environment (defaults in brackets):
#   BUILD [build]   DATA [../shared/data/glove]   OUT [/tmp/quality-study] (never inside the repo)
#   EPOCHS [30]  SEEDS ["0 1 2"]  JOBS [2] runs at once (each trains on one thread, niced)
#   VARIANTS ["base ema aug wd cosine best"]: levers joined by "+" combine (ema+cosine), and
#            "@N" trains N epochs instead of EPOCHS (base@60); "best" trains configs/transformer-rot6d-best.json
#            for its own training.epochs
#   ENSEMBLES ["base"] variants whose seeds are averaged (set and empty: none)
# Each variant is configs/transformer-rot6d.json with its levers' patches (below) merged in by jq,
# except "best", which is configs/transformer-rot6d-best.json as committed. A run whose files exist is
# skipped, so an interrupted study resumes. Needs jq (apt-get install jq).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${BUILD:-build}"
DATA="${DATA:-../shared/data/glove}"
OUT="${OUT:-/tmp/quality-study}"
EPOCHS="${EPOCHS:-30}"
SEEDS="${SEEDS:-0 1 2}"
JOBS="${JOBS:-2}"
VARIANTS="${VARIANTS:-base ema aug wd cosine best}"
ENSEMBLES="${ENSEMBLES-base}"  # set and empty: no ensembles
TABLE_ONLY="${TABLE_ONLY:-0}"
BIN="$BUILD/apps/train/handretarget-train"
[ -x "$BIN" ] || { echo "no $BIN: run scripts/build.sh first" >&2; exit 1; }
command -v jq > /dev/null || { echo "quality_study.sh needs jq (apt-get install jq)" >&2; exit 1; }
TRAIN_CSV="$DATA/hand_dataset_3_fingers.csv"
TEST_FILES="hand_dataset_4 hand_dataset_5"
BASE_CONFIG=configs/transformer-rot6d.json
mkdir -p "$OUT/configs" "$OUT/runs"

# The lever each variant changes, as a patch of the base config (jq's recursive merge).
patch_of() {
  case "$1" in
    base) echo '{}' ;;
    ema) echo '{"training": {"ema_decay": 0.999}}' ;;
    aug) echo '{"training": {"augment": {"noise": 0.01, "gain": 0.05, "offset": 0.03}}}' ;;
    noise) echo '{"training": {"augment": {"noise": 0.005}}}' ;;
    drop0) echo '{"model": {"dropout": 0.0}}' ;;
    drop2) echo '{"model": {"dropout": 0.2}}' ;;
    lr2) echo '{"training": {"lr": 0.002}}' ;;
    geo) echo '{"training": {"loss": "mse+geodesic"}}' ;;
    wd) echo '{"training": {"weight_decay": 1e-4}}' ;;
    cosine) echo '{"training": {"schedule": "cosine", "warmup_epochs": 2}}' ;;
    *) echo "unknown variant $1" >&2; return 1 ;;
  esac
}

# A variant is levers joined by "+" (ema+cosine), optionally "@N" for N epochs instead of EPOCHS.
config_of() {
  local v="${1%@*}" f="$OUT/configs/$1.json"
  if [ "$v" = best ]; then
    jq '.training.threads = 1' configs/transformer-rot6d-best.json > "$f"
  else
    local merged="$(jq '.training.threads = 1' "$BASE_CONFIG")" lever
    for lever in ${v//+/ }; do
      merged="$(jq --argjson p "$(patch_of "$lever")" '. * $p' <<< "$merged")"
    done
    echo "$merged" > "$f"
  fi
  echo "$f"
}
epochs_of() {
  case "$1" in
    *@*) echo "${1##*@}" ;;
    best) jq .training.epochs configs/transformer-rot6d-best.json ;;
    *) echo "$EPOCHS" ;;
  esac
}

# One seed of one variant: train (by-file test set: both files pooled), then each file alone.
run_one() {
  local v="$1" seed="$2" name="$1-s$2"
  local dir="$OUT/runs"
  if [ ! -f "$dir/$name.json" ]; then
    nice -n 10 "$BIN" --config "$(config_of "$v")" --data "$TRAIN_CSV" \
      --test-data "$DATA/hand_dataset_4.csv" "$DATA/hand_dataset_5.csv" --epochs "$(epochs_of "$v")" --seed "$seed" \
      --out "$dir/$name.hrm" --metrics "$dir/$name.tmp.json" --quiet > "$dir/$name.log"
    mv "$dir/$name.tmp.json" "$dir/$name.json"
  fi
  for f in $TEST_FILES; do
    [ -f "$dir/$name.$f.json" ] && continue
    nice -n 10 "$BIN" eval --model "$dir/$name.hrm" --data "$DATA/$f.csv" --metrics "$dir/$name.$f.tmp.json" \
      > "$dir/$name.$f.log"
    mv "$dir/$name.$f.tmp.json" "$dir/$name.$f.json"
  done
  echo "done $name: $(jq -r '"geodesic \(.geod_deg) MAE \(.mae_deg)"' "$dir/$name.json")"
}

if [ "$TABLE_ONLY" != 1 ]; then
  # Seeds outermost, so a study cut short still has complete paired seeds.
  for seed in $SEEDS; do
    for v in $VARIANTS; do
      while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do wait -n; done
      run_one "$v" "$seed" &
    done
  done
  wait
  for v in $ENSEMBLES; do
    models=()
    for seed in $SEEDS; do models+=("$OUT/runs/$v-s$seed.hrm"); done
    for f in $TEST_FILES pooled; do
      out="$OUT/runs/ensemble-$v.$f.json"
      [ -f "$out" ] && continue
      data=("$DATA/$f.csv")
      [ "$f" = pooled ] && data=("$DATA/hand_dataset_4.csv" "$DATA/hand_dataset_5.csv")
      nice -n 10 "$BIN" eval --model "${models[@]}" --data "${data[@]}" --metrics "$out.tmp" \
        > "$OUT/runs/ensemble-$v.$f.log"
      mv "$out.tmp" "$out"
    done
  done
fi

# ---- The table: mean ± sample standard deviation over seeds, and the per-seed values.
stat() {  # numbers on stdin -> "mean ± sd (a / b / c)"
  awk '{ v[NR] = $1; s += $1 } END {
    if (NR == 0) { print "–"; exit }
    m = s / NR; ss = 0; for (i = 1; i <= NR; ++i) ss += (v[i] - m) ^ 2
    sd = NR > 1 ? sqrt(ss / (NR - 1)) : 0
    list = sprintf("%.3f", v[1]); for (i = 2; i <= NR; ++i) list = list sprintf(" / %.3f", v[i])
    if (NR == 1) printf "%.3f", m; else printf "%.3f ± %.3f (%s)", m, sd, list }'
}
mean() { awk '{ s += $1 } END { if (NR) printf "%.6f", s / NR }'; }
# The run files of a variant's seeds, or of its ensemble: prefix and suffix of each.
runs_of() {
  local v="$1"
  case "$v" in
    ensemble:*) if [ -f "$OUT/runs/ensemble-${v#ensemble:}.pooled.json" ]; then echo "$OUT/runs/ensemble-${v#ensemble:}"; fi ;;
    *) for seed in $SEEDS; do if [ -f "$OUT/runs/$v-s$seed.json" ]; then echo "$OUT/runs/$v-s$seed"; fi; done ;;
  esac
}
field() {  # variant suffix jq-expression -> one value per run ("" suffix: both files pooled)
  local v="$1" suffix="$2" expr="$3" r
  for r in $(runs_of "$v"); do
    case "$v:$suffix" in ensemble:*:) jq -r "$expr" "$r.pooled.json" ;; *) jq -r "$expr" "$r$suffix.json" ;; esac
  done
}
training_field() {  # the training run's own figures; an ensemble has none
  case "$1" in ensemble:*) echo "–" ;; *) field "$1" "" "$2" | stat ;; esac
}
file_mean() {  # variant jq-expression -> per run, the mean of the two test files' figures
  local v="$1" expr="$2" r
  for r in $(runs_of "$v"); do
    echo "$(jq -r "$expr" "$r.hand_dataset_4.json") $(jq -r "$expr" "$r.hand_dataset_5.json")" | awk '{ print ($1 + $2) / 2 }'
  done
}
first=$(ls "$OUT"/runs/*-s*.json | grep -v hand_dataset | head -1)
recorded=$(jq -r '.geod_smoothness_true_deg * 1000 | round / 1000' "$first")
base_geod=$(file_mean base .geod_deg | mean)
echo "| variant | runs | hand_dataset_4 geodesic (°) | hand_dataset_4 Euler MAE (°) | hand_dataset_5 geodesic (°) | hand_dataset_5 Euler MAE (°) | mean of the two files: geodesic (°) | vs base | mean of the two files: Euler MAE (°) | both pooled: frame-to-frame geodesic change, predicted (recorded $recorded) (°) | best epoch | s/epoch |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
rows="$VARIANTS"
for v in $ENSEMBLES; do rows="$rows ensemble:$v"; done
for v in $rows; do
  n=$(runs_of "$v" | wc -l)
  [ "$n" -gt 0 ] || continue
  g=$(file_mean "$v" .geod_deg | mean)
  delta=$(awk -v g="$g" -v b="$base_geod" 'BEGIN { if (b > 0) printf "%+.1f%%", 100 * (g - b) / b; else print "–" }')
  label="$v"
  [ "${v#ensemble:}" != "$v" ] && label="ensemble of the ${v#ensemble:} seeds (chordal mean)"
  echo "| $label | $n | $(field "$v" .hand_dataset_4 .geod_deg | stat) | $(field "$v" .hand_dataset_4 .mae_deg | stat) |" \
    "$(field "$v" .hand_dataset_5 .geod_deg | stat) | $(field "$v" .hand_dataset_5 .mae_deg | stat) |" \
    "$(file_mean "$v" .geod_deg | stat) | $delta | $(file_mean "$v" .mae_deg | stat) |" \
    "$(field "$v" "" .geod_smoothness_pred_deg | stat) | $(training_field "$v" .best_epoch) | $(training_field "$v" .s_per_epoch) |"
done
