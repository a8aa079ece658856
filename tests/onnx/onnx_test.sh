#!/usr/bin/env bash
# The ONNX export checked for real (docs/onnx.md):
#   onnx_test.sh prepare WORK SRC PREDICT TRAIN TOOL
#       synthetic recordings; every tests/onnx/configs/*.json trained for a few epochs; each model
#       exported (default opset 15); `handretarget-predict csv` on every recording (synthetic, one
#       with NaN/Inf/out-of-range inputs, and the real ones in SRC/../shared/data/glove when
#       present); the decoder-only graphs and cases and each model's weight-perturbed export
#       (TOOL = handretarget_onnx_test_tool); an FCNN whose weights overflow (the reply guard);
#       the command's refusals.
#   onnx_test.sh check WORK      python3-onnx: check_model(full_check) and shape inference
#   onnx_test.sh parity WORK SRC onnxruntime-node against `handretarget-predict csv`, every row
# Exit 77 (ctest SKIP_RETURN_CODE) with "SKIPPED: ..." when python3-onnx or the installed
# onnxruntime-node is missing (scripts/install-deps.sh installs both).
set -euo pipefail
mode=$1 WORK=$2

# model name -> fingers of its synthetic training data (both layouts are covered).
fingers_of() {
  case "$1" in
    fcnn-raw-c1|fcnn-quat-c1|transformer-sincos-c1|transformer-quat-c4) echo 5 ;;
    *) echo 3 ;;
  esac
}

prepare() {
  local SRC=$1 PREDICT=$2 TRAIN=$3 TOOL=$4
  rm -rf "$WORK"
  mkdir -p "$WORK/models" "$WORK/inputs" "$WORK/pred" "$WORK/decode"
  cd "$WORK"
  for f in 3 5; do
    "$TRAIN" synth --fingers "$f" --rows 1200 --seed "$f" --out "inputs/synth$f.csv" >/dev/null
  done
  # Glove-only stream with non-finite and out-of-range cells: a NaN at rows 7k+3 and an Inf
  # (alternating sign) at rows 7k+5, never in row 0 and never twice in a row in one column, so the
  # last valid value is always inside a window of 2+ frames; -0.25 / 1.5 at rows 5k+1.
  awk -F', *' 'NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; print "ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction"; next }
    { r = NR - 2; split("", v)
      v[0] = $col["ThumbClosure"]; v[1] = $col["IndexClosure"]; v[2] = $col["MiddleClosure"]; v[3] = $col["ThumbAbduction"]
      if (r % 7 == 3) v[int(r / 7) % 4] = "nan"
      if (r % 7 == 5) v[(int(r / 7) + 1) % 4] = (int(r / 7) % 2 ? "inf" : "-inf")
      if (r % 5 == 1) v[2] = (int(r / 5) % 2 ? "1.5" : "-0.25")
      print v[0] "," v[1] "," v[2] "," v[3] }' inputs/synth3.csv > inputs/nonfinite.csv
  local real="$SRC/../shared/data/glove"
  if [ -d "$real" ]; then
    for f in "$real"/*.csv; do
      local b
      b=$(basename "$f" .csv)
      if head -1 "$f" | grep -q ThumbAbduction; then
        cp "$f" "inputs/real-$b.csv"
      else
        # The old logger had no ThumbAbduction (its README): fixed at 0.5 as `train --missing-abduction`.
        awk 'NR == 1 { print $0 ",ThumbAbduction"; next } { print $0 ",0.5" }' "$f" > "inputs/real-$b.csv"
      fi
    done
  else
    echo "SKIPPED: real recordings (no $real); synthetic recordings only"
  fi
  local pids=() names=()
  for cfg in "$SRC"/tests/onnx/configs/*.json; do
    local name
    name=$(basename "$cfg" .json)
    names+=("$name")
    "$TRAIN" --config "$cfg" --data "inputs/synth$(fingers_of "$name").csv" --out "models/$name.hrm" \
      --quiet > "models/$name.train.log" 2>&1 &
    pids+=($!)
    if [ ${#pids[@]} -ge 2 ]; then wait "${pids[0]}"; pids=("${pids[@]:1}"); fi
  done
  for p in "${pids[@]}"; do wait "$p"; done
  for name in "${names[@]}"; do
    "$PREDICT" export --model "models/$name.hrm" --out "models/$name.onnx"
    # Three perturbed exports: one random direction can miss the direction a row is sensitive in.
    for seed in 1 2 3; do "$TOOL" perturb "models/$name.hrm" "models/$name.perturbed.$seed" $seed; done
    for in in inputs/*.csv; do
      "$PREDICT" csv --model "models/$name.hrm" --in "$in" --out "pred/$name--$(basename "$in")" >/dev/null
    done
  done
  # --mirror: the mirrored graph against csv --mirror, for an FCNN and a Transformer (parity.js
  # compares every models/NAME.onnx with pred/NAME--INPUT.csv).
  for name in fcnn-sincos-c1 transformer-sincos-c4-pca-loss; do
    [ -f "models/$name.hrm" ] || continue
    "$PREDICT" export --model "models/$name.hrm" --mirror --out "models/$name-mirror.onnx" >/dev/null
    for seed in 1 2 3; do "$TOOL" perturb "models/$name.hrm" "models/$name-mirror.perturbed.$seed" $seed mirror; done
    for in in inputs/*.csv; do
      "$PREDICT" csv --model "models/$name.hrm" --mirror --in "$in" --out "pred/$name-mirror--$(basename "$in")" >/dev/null
    done
  done
  # The reply guard: an FCNN whose weights overflow for some inputs, against csv's guard
  # (parity.js overflowCheck; csv's stdout says how many replies it replaced).
  "$TOOL" overflow models/fcnn-sincos-c1.hrm overflow.hrm
  "$PREDICT" export --model overflow.hrm --out models/overflow-fcnn-sincos-c1.onnx >/dev/null
  for in in inputs/*.csv; do
    "$PREDICT" csv --model overflow.hrm --in "$in" --out "pred/overflow-fcnn-sincos-c1--$(basename "$in")" \
      > "pred/overflow-fcnn-sincos-c1--$(basename "$in").log"
  done
  # Every opset the graph allows, for the checker (the Transformer is the one with ReduceMean).
  for opset in 11 13 17; do
    "$PREDICT" export --model models/transformer-sincos-c4-pca-loss.hrm --opset $opset \
      --out "models/opset$opset-transformer-sincos-c4-pca-loss.onnx" >/dev/null
  done
  "$TOOL" decode decode

  # Refusals: each must fail with its message and write nothing.
  expect_refusal() {  # expect_refusal PATTERN OUT -- command...
    local pattern=$1 out=$2
    shift 3
    if "$@" > refusal.out 2> refusal.err; then echo "FAIL: '$*' succeeded"; exit 1; fi
    if ! grep -q -- "$pattern" refusal.err; then echo "FAIL: '$*' said:"; cat refusal.err; exit 1; fi
    if [ -n "$out" ] && [ -e "$out" ]; then echo "FAIL: '$*' wrote $out"; exit 1; fi
    echo "refused as expected: $(head -1 refusal.err)"
  }
  local m=models/fcnn-sincos-c1.hrm
  expect_refusal "Clip (min and max as inputs) needs opset 11" bad.onnx -- "$PREDICT" export --model $m --out bad.onnx --opset 10
  expect_refusal "ReduceMean" bad.onnx -- "$PREDICT" export --model models/transformer-sincos-c1.hrm --out bad.onnx --opset 18
  expect_refusal "opset 18 is not supported" bad.onnx -- "$PREDICT" export --model $m --out bad.onnx --opset 18
  cp $m copy.hrm
  local before
  before=$(sha256sum copy.hrm)
  expect_refusal "is the model file" "" -- "$PREDICT" export --model copy.hrm --out ./copy.hrm
  ln -f copy.hrm hardlink.hrm
  expect_refusal "is the model file" "" -- "$PREDICT" export --model copy.hrm --out hardlink.hrm
  [ "$(sha256sum copy.hrm)" = "$before" ] || { echo "FAIL: the model file changed"; exit 1; }
  "$TOOL" unfinished $m unfinished.hrm.partial
  expect_refusal "unfinished training run's checkpoint" bad.onnx -- "$PREDICT" export --model unfinished.hrm.partial --out bad.onnx
  head -c 300 $m > truncated.hrm
  expect_refusal "truncated.hrm" bad.onnx -- "$PREDICT" export --model truncated.hrm --out bad.onnx
  echo "prepared ${#names[@]} models in $WORK"
}

check() {
  if ! /usr/bin/python3 -c "import onnx" 2>/dev/null; then
    echo "SKIPPED: python3-onnx is not installed (scripts/install-deps.sh)"
    exit 77
  fi
  /usr/bin/python3 "$(dirname "$0")/check_models.py" "$WORK"
}

parity() {
  local SRC=$1
  if [ ! -d "$SRC/tests/onnx/node_modules/onnxruntime-node" ] || ! command -v node >/dev/null; then
    echo "SKIPPED: node or tests/onnx/node_modules/onnxruntime-node missing (scripts/install-deps.sh)"
    exit 77
  fi
  node "$SRC/tests/onnx/parity.js" "$WORK"
}

case "$mode" in
  prepare) prepare "$3" "$4" "$5" "$6" ;;
  check) check ;;
  parity) parity "$3" ;;
  *) echo "usage: onnx_test.sh prepare|check|parity WORK ..."; exit 2 ;;
esac
