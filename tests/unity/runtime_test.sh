#!/usr/bin/env bash
# The in-process C# model runtime (apps/unity/Runtime/HandRetargetModel.cs and friends) under Mono.
# usage: runtime_test.sh MODE PREDICT_BIN TRAIN_BIN WORK_DIR SOURCE_DIR [GLOVE_DATA_DIR]
#   models    (ctest fixture) compile RuntimeTest.exe (and the MonoBehaviours against the
#             UnityEngine stand-in, and the runtime without Vector4), write synthetic
#             recordings, train one small model per kind below and run `handretarget-predict
#             csv` over the recordings
#   parity    C# Predict over every row, in order, against the CLI's angles, both kernels:
#             within 1e-3 deg geodesic per joint; model summaries equal `handretarget-predict info`
#   real      the same on every real recording in GLOVE_DATA_DIR (SKIPPED, exit 77, if none)
#   alloc     no heap allocation per Predict after the first call, replies replaced or not
#   badfiles  corrupt files (truncated at every offset, flipped bits, versions, NaN, shapes, ...)
#   loader    files for every content check of the C++ loader, its boundary values, overflowing
#             weights and 300 seeded bit flips (LoaderTest.cs craft): C# must load exactly the
#             files `handretarget-predict csv` loads, with the same finite angles, and refuse the
#             rest naming the field
#   sweep     truncations, bit flips, huge size fields and 11-100 MB headers: no exception but
#             HandRetargetModelException, finite replies, bounded memory
#   json      the strict JSON reader
#   filters   the One Euro filter and mirroring on their own (parity also runs them against csv)
# Exit 77 (ctest SKIP_RETURN_CODE) with "SKIPPED: ..." when mcs, mono or System.Numerics.Vectors
# is missing.
set -euo pipefail
MODE=$1 PREDICT=$2 TRAIN=$3 WORK=$4 SRC=$5 GLOVE=${6:-}
for tool in mcs mono; do
  if ! command -v "$tool" >/dev/null; then
    echo "SKIPPED: $tool not found (Debian: apt-get install mono-mcs mono-runtime)"
    exit 77
  fi
done
RUNTIME="$SRC/apps/unity/Runtime"
# The runtime's files: everything that does not use UnityEngine.
CORE=("$RUNTIME/StrictJson.cs" "$RUNTIME/HandRetargetModelFile.cs" "$RUNTIME/HandRetargetModel.cs"
      "$RUNTIME/HandRetargetNetwork.cs" "$RUNTIME/HandRetargetPlan.cs" "$RUNTIME/HandRetargetDecoding.cs" "$RUNTIME/HandRetargetStream.cs"
      "$RUNTIME/HandRetargetFilters.cs")
REFS=(-r:System.Numerics.dll -r:System.Numerics.Vectors.dll)
TOLERANCE=1e-3
SMOOTH=1,0.3

# name fingers type context encoding [extra JSON members of "model"] [synergy JSON]
# Small sizes where the published ones would only slow the test; odd sizes (not multiples of the
# 16-output panels) and zero encoder layers on purpose.
MODELS=(
  "f-sincos-c1 5 fcnn 1 euler-sincos"
  "f-sincos-c4 3 fcnn 4 euler-sincos"
  "f-rot6d-c1 5 fcnn 1 rot6d"
  "f-rot6d-c4 3 fcnn 4 rot6d"
  "f-quat-c1 3 fcnn 1 quat"
  "f-quat-c4 5 fcnn 4 quat"
  "f-pca-c1 5 fcnn 1 euler-sincos - {\"mode\":\"pca-output\",\"components\":10}"
  "f-pca-c4 3 fcnn 4 rot6d - {\"mode\":\"pca-output\",\"components\":9}"
  "f-raw-c1 5 fcnn 1 euler-raw"
  "f-pcaloss-c1 5 fcnn 1 quat - {\"mode\":\"pca-loss\",\"components\":12}"
  "f-odd-c2 5 fcnn 2 euler-sincos \"hidden\":[40,24,17],\"between\":[\"none\",\"batchnorm\",\"dropout\"],\"leaky_slope\":0.2"
  "f-ae-c1 3 fcnn 1 euler-sincos \"hidden\":[64,32],\"between\":[\"batchnorm\",\"none\"] {\"mode\":\"ae-latent\",\"latent\":6,\"autoencoder\":{\"hidden\":[32,16],\"epochs\":1}}"
  "t-sincos-c1 5 transformer 1 euler-sincos"
  "t-sincos-c4 5 transformer 4 euler-sincos \"d_model\":64,\"layers\":2,\"ff\":128,\"embed_hidden\":32,\"head_hidden\":32"
  "t-rot6d-c1 3 transformer 1 rot6d \"d_model\":64,\"layers\":2,\"ff\":128,\"embed_hidden\":32,\"head_hidden\":32"
  "t-rot6d-c4 5 transformer 4 rot6d"
  "t-quat-c1 5 transformer 1 quat \"d_model\":32,\"heads\":2,\"layers\":1,\"ff\":64,\"embed_hidden\":16,\"head_hidden\":16"
  "t-quat-c4 3 transformer 4 quat \"d_model\":48,\"heads\":3,\"layers\":2,\"ff\":72,\"embed_hidden\":20,\"head_hidden\":24"
  "t-pca-c1 5 transformer 1 euler-sincos - {\"mode\":\"pca-output\",\"components\":10}"
  "t-pca-c4 3 transformer 4 quat \"d_model\":64,\"layers\":2,\"ff\":128,\"embed_hidden\":32,\"head_hidden\":32 {\"mode\":\"pca-output\",\"components\":7}"
  "t-raw-c4 3 transformer 4 euler-raw \"d_model\":24,\"heads\":2,\"layers\":1,\"ff\":40,\"embed_hidden\":12,\"head_hidden\":10"
  "t-zero-c3 5 transformer 3 euler-sincos \"d_model\":32,\"layers\":0,\"embed_hidden\":16,\"head_hidden\":16"
)

# The real recordings have ~17k rows: a subset covering both architectures, contexts 1 and 4 and
# every encoding keeps the run short.
REAL_MODELS=(f-sincos-c1 f-quat-c4 t-sincos-c4 t-rot6d-c1 t-pca-c4)

model_names() { for m in "${MODELS[@]}"; do echo "${m%% *}"; done; }

compile() {
  local tests=("$SRC/tests/unity/RuntimeTest.cs" "$SRC/tests/unity/LoaderTest.cs")
  mcs -warn:4 -warnaserror "${REFS[@]}" -out:RuntimeTest.exe "${tests[@]}" "${CORE[@]}"
  # Without System.Numerics: the plain kernel alone must build too.
  mcs -warn:4 -warnaserror -define:HANDRETARGET_NO_VECTOR4 -out:RuntimeTestPlain.exe "${tests[@]}" "${CORE[@]}"
  mcs -warn:4 -warnaserror -optimize+ "${REFS[@]}" -out:RuntimeTiming.exe "$SRC/tests/unity/RuntimeTiming.cs" "${CORE[@]}"
  # HandRetargetLocal and the other MonoBehaviours type-check against the UnityEngine stand-in.
  mcs -warn:4 -warnaserror -target:library "${REFS[@]}" -out:unity-scripts.dll "$SRC/tests/unity/UnityEngineStub.cs" "$RUNTIME"/*.cs "$RUNTIME"/Components/*.cs
  echo "compiled RuntimeTest.exe, RuntimeTestPlain.exe, RuntimeTiming.exe and the MonoBehaviours"
}

write_config() {  # name type context encoding model_extra synergy
  local extra="" synergy=""
  [ "$5" != "-" ] && extra=", $5"
  [ -n "$6" ] && synergy=", \"synergy\": $6"
  cat > "$1.json" <<EOF
{"model": {"type": "$2"$extra},
 "encoding": {"name": "$4"},
 "data": {"context": $3, "filter": true, "zscore_threshold": 2.5},
 "split": {"mode": "random", "test_fraction": 0.2, "validation_fraction": 0.1, "seed": 42,
           "selection": "validation", "statistics": "train"},
 "training": {"epochs": 1, "batch_size": 64, "lr": 0.001, "weight_decay": 1e-5,
              "plateau": {"patience": 10, "factor": 0.5}, "seed": 0, "loss": "weighted_mse", "sin_weight": 2.0}$synergy}
EOF
}

setup_models() {
  rm -rf "$WORK"
  mkdir -p "$WORK"
  cd "$WORK"
  if [ ! -f /usr/lib/mono/4.5/System.Numerics.Vectors.dll ] && ! ls /usr/lib/mono/gac/System.Numerics.Vectors >/dev/null 2>&1; then
    echo "SKIPPED: System.Numerics.Vectors not installed (Debian: apt-get install libmono-system-numerics-vectors4.0-cil)"
    exit 77
  fi
  compile
  "$TRAIN" synth --fingers 5 --rows 1000 --seed 5 --out synth5.csv >/dev/null
  "$TRAIN" synth --fingers 3 --rows 1000 --seed 3 --out synth3.csv >/dev/null
  # The input policy: NaN/Inf before and after valid values, out-of-range and denormal values.
  {
    echo "TimeStamp,ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction"
    echo "0,NaN,Infinity,-Infinity,0.5"
    echo "0.05,-1,2,1e30,-Infinity"
    awk 'BEGIN { for (i = 0; i < 40; ++i) printf "%g,%.6g,%.6g,%.6g,%.6g\n", 0.1 + i * 0.05, (i % 5) / 4, (i % 7) / 6, (i % 3) / 2, (i % 11) / 10 }'
    echo "2.1,NaN,0.5,Infinity,0.25"
    echo "2.15,0.3,NaN,0.6,NaN"
    echo "2.2,1.5e-45,0.999999,0.000001,1"
    echo "2.25,-0,1.0000001,-1e-30,nan"
  } > policy.csv
  for m in "${MODELS[@]}"; do
    read -r name fingers type context encoding extra synergy <<< "$m"
    write_config "$name" "$type" "$context" "$encoding" "${extra:--}" "${synergy:-}"
    "$TRAIN" --config "$name.json" --data "synth$fingers.csv" --out "$name.hrm" --quiet > "$name.train.out"
    "$PREDICT" info --model "$name.hrm" | sed -n 's/^summary *//p' > "$name.summary"
    "$PREDICT" csv --model "$name.hrm" --in "synth$fingers.csv" --out "$name.synth.csv" > /dev/null
    "$PREDICT" csv --model "$name.hrm" --in policy.csv --out "$name.policy.csv" > /dev/null
    echo "$fingers" > "$name.fingers"
    # Smoothing and mirroring as csv applies them, for the parity runs with --smooth/--mirror.
    "$PREDICT" csv --model "$name.hrm" --in "synth$fingers.csv" --out "$name.smooth.csv" --smooth "$SMOOTH" --mirror > /dev/null
    echo "trained $name: $(cat "$name.summary")"
  done
  # A small model for the byte-level tests: every truncation of it is loaded.
  write_config tiny fcnn 1 euler-sincos '"hidden":[8],"between":["batchnorm"]' ""
  "$TRAIN" --config tiny.json --data synth3.csv --out tiny.hrm --quiet > tiny.train.out
}

run_parity() {  # model kernels [inputs expected]...
  local model=$1 kernels=$2
  shift 2
  local compares=()
  while [ $# -gt 0 ]; do compares+=(--compare "$1" "$2"); shift 2; done
  mono RuntimeTest.exe parity --model "$model" --kernels "$kernels" --tolerance "$TOLERANCE" "${compares[@]}" | tee -a "$LOG"
}

worst() {  # the largest "worst geodesic difference" in $LOG
  sed -n 's/.*worst geodesic difference \([^ ]*\) deg.*/\1/p' "$LOG" | sort -g | tail -1
}

cd "$WORK" 2>/dev/null || true
LOG="$MODE.log"  # parity and real run at the same time in WORK
case "$MODE" in
  models)
    setup_models
    ;;
  parity)
    : > "$LOG"
    for name in $(model_names); do
      run_parity "$name.hrm" plain,vector4 policy.csv "$name.policy.csv" "synth$(cat "$name.fingers").csv" "$name.synth.csv"
      # The C# summary must be the C++ one (same architecture, sizes, parameter count).
      cs=$(grep "^model $name.hrm: " "$LOG" | tail -1 | sed "s/^model $name.hrm: //")
      if [ "$cs" != "$(cat "$name.summary")" ]; then
        echo "FAIL: $name: C# summary '$cs' differs from handretarget-predict info's '$(cat "$name.summary")'"
        exit 1
      fi
    done
    # Smoothed (on synth's TimeStamp column) and mirrored, as handretarget-predict csv --smooth --mirror.
    for name in $(model_names); do
      mono RuntimeTest.exe parity --model "$name.hrm" --kernels vector4 --tolerance "$TOLERANCE" --smooth "$SMOOTH" --mirror \
        --compare "synth$(cat "$name.fingers").csv" "$name.smooth.csv" | tee -a "$LOG"
    done
    # The build without Vector4 computes the same.
    mono RuntimeTestPlain.exe parity --model t-pca-c4.hrm --kernels plain --compare synth3.csv t-pca-c4.synth.csv | tee -a "$LOG"
    echo "unity runtime parity: $(grep -c '^parity' "$LOG") runs, worst geodesic difference $(worst) deg (tolerance $TOLERANCE)"
    ;;
  real)
    shopt -s nullglob
    files=()
    [ -n "$GLOVE" ] && files=("$GLOVE"/*.csv)
    if [ ${#files[@]} -eq 0 ]; then
      echo "SKIPPED: no real recordings in '${GLOVE:-(none given)}'"
      exit 77
    fi
    : > "$LOG"
    used=()
    for f in "${files[@]}"; do
      if head -1 "$f" | grep -q ThumbAbduction; then
        used+=("$f")
      else
        echo "$(basename "$f"): no ThumbAbduction column (an old 3-input log; handretarget-predict csv needs all 4), not used"
      fi
    done
    if [ ${#used[@]} -eq 0 ]; then
      echo "SKIPPED: no real recording in '$GLOVE' has the 4 glove inputs"
      exit 77
    fi
    for name in "${REAL_MODELS[@]}"; do
      pairs=()
      for f in "${used[@]}"; do
        out="real-$(basename "$f" .csv)-$name.csv"
        "$PREDICT" csv --model "$name.hrm" --in "$f" --out "$out" > /dev/null
        pairs+=("$f" "$out")
      done
      kernels=vector4
      case "$name" in f-sincos-c1|t-sincos-c4) kernels=plain,vector4 ;; esac
      run_parity "$name.hrm" "$kernels" "${pairs[@]}"
    done
    echo "unity runtime on ${#used[@]} real recordings: $(grep -c '^parity' "$LOG") runs, worst geodesic difference $(worst) deg (tolerance $TOLERANCE)"
    ;;
  alloc)
    for name in f-sincos-c1 f-pca-c4 t-sincos-c1 t-rot6d-c4 t-pca-c4 t-zero-c3; do
      mono RuntimeTest.exe alloc --model "$name.hrm"
    done
    # The finite-reply guard's replacement path allocates nothing either.
    mono RuntimeTest.exe alloc --model f-quat-c1.hrm --overflow f-quat-c1.hrm
    ;;
  badfiles)
    mono RuntimeTest.exe badfiles --model tiny.hrm
    ;;
  json)
    mono RuntimeTest.exe json
    ;;
  loader)
    rm -rf loader
    mono RuntimeTest.exe craft --dir loader --fcnn tiny.hrm --transformer t-quat-c1.hrm --pca f-pca-c1.hrm --ae f-ae-c1.hrm \
      --overflow f-quat-c1.hrm
    # The C++ verdict on each file: csv's exit status (0 with the angles in FILE.csv, else the
    # first line of its error); --allow-incomplete as the C# loader does not look at training.
    : > loader/cpp.txt
    while IFS=$'\t' read -r file label expect; do
      if "$PREDICT" csv --allow-incomplete --model "loader/$file" --in policy.csv --out "loader/$file.csv" > /dev/null 2> loader/stderr; then
        printf '%s\t0\n' "$file" >> loader/cpp.txt
      else
        printf '%s\t%s\t%s\n' "$file" "$?" "$(head -1 loader/stderr | cut -c1-300)" >> loader/cpp.txt
      fi
    done < loader/cases.txt
    mono RuntimeTest.exe judge --dir loader --probe policy.csv
    rm -rf loader
    ;;
  sweep)
    mono RuntimeTest.exe sweep --model tiny.hrm --transformer t-quat-c1.hrm
    ;;
  filters)
    mono RuntimeTest.exe filters
    ;;
  *)
    echo "unknown mode '$MODE'"
    exit 2
    ;;
esac
