#!/usr/bin/env bash
# Runs each libFuzzer target of a -DHANDRETARGET_FUZZ=ON build for SECONDS each, all targets at
# once (each is one single-threaded process: on two cores they run side by side), from the
# committed seeds; exits non-zero if any target finds a crash, a leak or a timeout.
#   scripts/fuzz.sh [BUILD_DIR (build-fuzz)] [SECONDS (60)]
# New corpus entries go to BUILD_DIR/corpus/<target>/ (libFuzzer's first directory); the committed
# seeds in tests/fuzz/corpus/ and tests/fuzz/regressions/ are read only. A finding leaves
# BUILD_DIR/findings/<target>-crash-*: add it to tests/fuzz/regressions/<target>/ once fixed,
# where the normal test suite replays it.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build-fuzz}"
seconds="${2:-60}"
targets=(csv model_file hello)
for target in "${targets[@]}"; do
  exe="$build/tests/fuzz/handretarget_fuzz_$target"
  [ -x "$exe" ] || { echo "fuzz: $exe is missing (configure $build with -DHANDRETARGET_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++)"; exit 1; }
done
mkdir -p "$build/findings"
pids=()
for target in "${targets[@]}"; do
  exe="$build/tests/fuzz/handretarget_fuzz_$target"
  mkdir -p "$build/corpus/$target"
  seeds=("tests/fuzz/corpus/$target")
  if [ -d "tests/fuzz/regressions/$target" ]; then seeds+=("tests/fuzz/regressions/$target"); fi
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$exe" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$build/findings/$target-" "$build/corpus/$target" "${seeds[@]}" \
    >"$build/fuzz-$target.log" 2>&1 &
  pids+=($!)
done
failed=0
for i in "${!targets[@]}"; do
  target=${targets[$i]}
  if wait "${pids[$i]}"; then
    echo "fuzz: $target: $(grep -E '^(Done|stat::number_of_executed_units)' "$build/fuzz-$target.log" | tr '\n' ' ')"
  else
    failed=1
    echo "fuzz: $target FAILED; the end of $build/fuzz-$target.log:"
    tail -n 60 "$build/fuzz-$target.log"
  fi
done
exit $failed
