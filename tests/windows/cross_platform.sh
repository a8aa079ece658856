#!/usr/bin/env bash
# Linux and Windows (under Wine) builds agree: the same data and seed train the same model on
# both, a model written by either predicts the same angles on both, and the apps print the same
# help, error messages and exit codes. Prints what is bit-identical and what differs by how much.
#   cross_platform.sh WINE TRAIN.exe PREDICT.exe LINUX_TRAIN LINUX_PREDICT CONFIG WORK_DIR
# Exit 77 (skipped) without the Linux apps.
set -euo pipefail
wine=$1 wtrain=$2 wpredict=$3 ltrain=$4 lpredict=$5 config=$6 work=$7
if [ ! -x "$ltrain" ] || [ ! -x "$lpredict" ]; then
  echo "SKIPPED: the Linux apps are not built ($ltrain); scripts/test-windows.sh builds them"
  exit 77
fi
rm -rf "$work" && mkdir -p "$work" && cd "$work"
cp "$config" config.json
fail=0

# Angles in degrees: the largest difference over every cell (wrapped, so 179.99 vs -179.99 is close).
max_diff() {
  awk -F, 'NR == FNR { if (FNR > 1) for (i = 1; i <= NF; i++) a[FNR, i] = $i; next }
           FNR > 1 { for (i = 1; i <= NF; i++) { d = a[FNR, i] - $i; if (d < 0) d = -d; if (d > 180) d = 360 - d;
                                                   if (d > m) m = d } }
           END { printf "%.3g", m + 0 }' "$1" "$2"
}
same_or_close() {  # what, file a, file b, tolerance in degrees
  if cmp -s "$2" "$3"; then
    echo "$1: bit-identical"
  else
    local d
    d=$(max_diff "$2" "$3")
    if awk -v d="$d" -v t="$4" 'BEGIN { exit !(d <= t) }'; then
      echo "$1: not bit-identical, largest difference $d deg (within $4)"
    else
      echo "FAIL $1: largest difference $d deg (more than $4)"
      fail=1
    fi
  fi
}

"$ltrain" synth --fingers 5 --rows 2000 --seed 11 --out linux-synth.csv >/dev/null
"$wine" "$wtrain" synth --fingers 5 --rows 2000 --seed 11 --out wine-synth.csv >/dev/null
if cmp -s linux-synth.csv wine-synth.csv; then echo "synthetic data, seed 11: bit-identical"; else echo "synthetic data, seed 11: differs (libm); both platforms train on the Linux file"; fi

"$ltrain" --config config.json --data linux-synth.csv --out linux.hrm --epochs 3 --seed 7 --quiet >/dev/null
"$wine" "$wtrain" --config config.json --data linux-synth.csv --out wine.hrm --epochs 3 --seed 7 --quiet >/dev/null
# Weights: the data section after the 24-byte preamble and the JSON header (docs/model-format.md).
weights() { local h; h=$(od -An -t u8 -j 16 -N 8 "$1" | tr -d ' '); tail -c +$((25 + h)) "$1"; }
if cmp -s <(weights linux.hrm) <(weights wine.hrm); then
  echo "trained weights (seed 7, 3 epochs): bit-identical on Linux and under Wine"
else
  echo "trained weights (seed 7, 3 epochs): differ between Linux and Wine; predictions compared below"
fi
for m in linux wine; do
  "$lpredict" csv --model $m.hrm --in linux-synth.csv --out $m-model-on-linux.csv >/dev/null
  "$wine" "$wpredict" csv --model $m.hrm --in linux-synth.csv --out $m-model-on-wine.csv >/dev/null
  same_or_close "the $m-trained model predicted on Linux and under Wine" $m-model-on-linux.csv $m-model-on-wine.csv 1e-3
done
same_or_close "the Linux- and the Wine-trained model, both predicted on Linux" linux-model-on-linux.csv wine-model-on-linux.csv 1e-2

# The same words and exit codes (Windows' console writes CRLF: compared without the CRs).
compare_run() {  # name, then the arguments
  local name=$1 lc=0 wc=0
  shift
  "$ltrain_or_predict" "$@" >l.out 2>l.err || lc=$?
  "$wine" "$wbin" "$@" >w.out 2>w.err || wc=$?
  if [ "$lc" -ne "$wc" ] || ! cmp -s l.out <(tr -d '\r' <w.out) || ! cmp -s l.err <(tr -d '\r' <w.err); then
    echo "FAIL $name: Linux exit $lc, Windows exit $wc"
    diff l.out <(tr -d '\r' <w.out) || true
    diff l.err <(tr -d '\r' <w.err) || true
    fail=1
  else
    echo "$name: same output and exit code ($lc)"
  fi
}
ltrain_or_predict=$ltrain wbin=$wtrain
compare_run "train --help" --help
compare_run "train with no arguments" 
compare_run "train: unknown option" --bogus 1
compare_run "train: missing data file" --config config.json --data absent.csv --out x.hrm
compare_run "train: bad number" synth --rows many --out x.csv
ltrain_or_predict=$lpredict wbin=$wpredict
compare_run "predict --help" --help
compare_run "predict: unknown command" bogus
compare_run "predict: missing model file" info --model absent.hrm
compare_run "predict: not a model file" info --model config.json
compare_run "predict info" info --model linux.hrm
compare_run "serve: port out of range" serve --model linux.hrm --port 70000
compare_run "serve: timeout out of range" serve --model linux.hrm --idle-timeout -1
compare_run "serve: non-loopback host" serve --model linux.hrm --host 0.0.0.0 --port 0
exit $fail
