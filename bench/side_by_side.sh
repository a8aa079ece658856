#!/usr/bin/env bash
# docs/performance.md's table, side by side on one machine and one data file: the PyTorch reference
# (../shared/anchors) and handretarget, with the ratio PyTorch / ours for every row.
#
#   bench/side_by_side.sh [BUILD_DIR] [DATA_CSV]
#     BUILD_DIR  a Release build of this tree (default: build); its bench, apps and loadgen are used
#     DATA_CSV   default: ../shared/data/glove/hand_dataset_3_fingers.csv
#   env: EPOCHS (default 10) training epochs per side (s/epoch is the mean of epochs 2..N, as
#        torch_reference.py reports it); REPS (default 5) Google Benchmark repetitions (medians);
#        REQUESTS (default 20000) timed round trips per client; THREADS training threads of ours
#        (default: unset, i.e. the config's default, training.threads = the hardware's threads up
#        to 2); TORCH_THREADS (default 2) torch's training threads (the issue's set-up).
#
# The round-trip rows also run against bench/transport_floor.c (the same framing, no model): the
# floor that loopback TCP, the scheduler and the clients set on this machine.
#
# Run from the project root (../shared must resolve). Needs the Debian packages of
# ../shared/anchors/README.md. The machine is shared: every figure is a median or a mean over
# many calls, and the ratios are what to compare.
set -euo pipefail

BUILD=${1:-build}
DATA=${2:-../shared/data/glove/hand_dataset_3_fingers.csv}
EPOCHS=${EPOCHS:-10}
REPS=${REPS:-5}
REQUESTS=${REQUESTS:-20000}
THREADS=${THREADS:-}
TORCH_THREADS=${TORCH_THREADS:-2}
ANCHORS=../shared/anchors
PY=/usr/bin/python3
OUT=$(mktemp -d /tmp/side_by_side.XXXXXX)
export LD_LIBRARY_PATH=/usr/lib/x86_64-linux-gnu/openblas-pthread OPENBLAS_NUM_THREADS=1

for f in "$BUILD/bench/handretarget_bench" "$BUILD/apps/train/handretarget-train" \
         "$BUILD/apps/predict/handretarget-predict" "$BUILD/apps/predict/handretarget-loadgen"; do
  [[ -x $f ]] || { echo "side_by_side: $f is missing; build $BUILD first" >&2; exit 2; }
done
[[ -f $DATA ]] || { echo "side_by_side: no data file $DATA" >&2; exit 2; }
echo "results in $OUT"

json() { $PY -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

# --- PyTorch -------------------------------------------------------------------------------
for model in fcnn transformer; do
  echo "== torch: train $model ($EPOCHS epochs, $TORCH_THREADS threads)"
  $PY $ANCHORS/torch_reference.py --model $model --train "$DATA" --epochs "$EPOCHS" \
      --threads "$TORCH_THREADS" --seed 0 --json "$OUT/torch_$model.json" --save "$OUT/torch_$model.pt" \
      > "$OUT/torch_$model.log"
  echo "== torch: latency $model"
  $PY $ANCHORS/torch_latency.py --ckpt "$OUT/torch_$model.pt" --threads 1 --calls 5000 --warmup 500 \
      --json "$OUT/torch_lat_$model.json" > "$OUT/torch_lat_$model.log"
done
gcc -O2 -o "$OUT/rtt_client" $ANCHORS/rtt_client.c -lm
for model in fcnn transformer; do
  port=$((65400 + RANDOM % 100))
  $PY $ANCHORS/torch_server.py --ckpt "$OUT/torch_$model.pt" --port $port --threads 1 \
      > "$OUT/torch_server_$model.log" 2>&1 &
  pid=$!
  sleep 8
  echo "== torch: round trip $model"
  "$OUT/rtt_client" $port 27 "$REQUESTS" 1000 > "$OUT/torch_rtt_$model.txt" || true
  kill $pid 2>/dev/null || true
  wait $pid 2>/dev/null || true
done

# --- handretarget ------------------------------------------------------------------------------
# The published protocol (test-set selection, no validation carve-out) trains on the same
# 80% of rows as torch_reference.py.
for model in fcnn transformer; do
  $PY - "$model" "$EPOCHS" "$THREADS" > "$OUT/config_$model.json" <<'EOF'
import json, sys
c = json.load(open("configs/fcnn-published.json"))
c["model"] = {"type": sys.argv[1]}
c["training"]["epochs"] = int(sys.argv[2])
if sys.argv[3]:
    c["training"]["threads"] = int(sys.argv[3])
print(json.dumps(c))
EOF
  echo "== ours: train $model"
  "$BUILD/apps/train/handretarget-train" --config "$OUT/config_$model.json" --data "$DATA" \
      --out "$OUT/ours_$model.hrm" --metrics "$OUT/ours_$model.json" --quiet > "$OUT/ours_$model.log"
  head -1 "$OUT/ours_$model.log"  # names the thread count and the CPU variant
done
echo "== ours: benchmarks (medians of $REPS)"
"$BUILD/bench/handretarget_bench" --benchmark_filter='BM_InferFcnn/plan:1|BM_InferTransformer/plan:1|BM_TrainEpoch' \
    --benchmark_repetitions="$REPS" --benchmark_report_aggregates_only=true \
    --benchmark_out="$OUT/ours_bench.json" --benchmark_out_format=json > "$OUT/ours_bench.txt"
# 16 clients three ways against the server on port $1; results in $OUT/$2<mode>$3.txt.
sixteen_clients() {
  local mode extra
  for mode in blocking loop spin; do
    case $mode in
      blocking) extra=() ;;
      loop) extra=(--threads 1) ;;
      spin) extra=(--threads 1 --spin) ;;
    esac
    "$BUILD/apps/predict/handretarget-loadgen" --port "$1" --clients 16 "${extra[@]}" \
        --requests $((REQUESTS / 4)) > "$OUT/$2$mode$3.txt"
  done
}

# Round trips: the server as shipped (--busy-poll 50) and always blocking (--busy-poll 0); 16
# clients as 16 blocking threads (Unity-like), on one event loop (as wrk), and on one spinning
# event loop (the client then costs the server no wake-ups: what the server alone sustains).
for busy in 50 0; do
  for model in fcnn transformer; do
    "$BUILD/apps/predict/handretarget-predict" serve --model "$OUT/ours_$model.hrm" --port 0 --busy-poll $busy \
        > "$OUT/ours_server_$model.log" 2>&1 &
    pid=$!
    for _ in $(seq 50); do
      port=$(grep -oE 'listening on [^ ]+ port [0-9]+' "$OUT/ours_server_$model.log" | head -1 | awk '{print $NF}' || true)
      [[ -n $port ]] && break
      sleep 0.2
    done
    echo "== ours: round trip $model, busy-poll $busy (port $port)"
    "$BUILD/apps/predict/handretarget-loadgen" --port "$port" --clients 1 --requests "$REQUESTS" \
        > "$OUT/ours_rtt_${model}_busy$busy.txt"
    if [[ $model == fcnn ]]; then
      sixteen_clients "$port" "ours_rtt16_" "_busy$busy"
    fi
    kill -TERM $pid 2>/dev/null || true
    wait $pid 2>/dev/null || true
  done
done

# The transport floor: bench/transport_floor.c answers the same frames with no model; the same
# clients against it show what loopback TCP and the scheduler alone cost on this machine.
gcc -O2 -o "$OUT/transport_floor" bench/transport_floor.c
port=$((65300 + RANDOM % 100))
"$OUT/transport_floor" $port > "$OUT/floor_server.log" 2>&1 &
pid=$!
sleep 0.5
echo "== transport floor (port $port)"
"$BUILD/apps/predict/handretarget-loadgen" --port "$port" --clients 1 --requests "$REQUESTS" > "$OUT/floor_rtt.txt"
sixteen_clients "$port" "floor_rtt16_" ""
kill $pid 2>/dev/null || true
wait $pid 2>/dev/null || true

# --- table ---------------------------------------------------------------------------------------
$PY - "$OUT" <<'EOF'
import json, re, sys
out = sys.argv[1]
J = lambda n: json.load(open(f"{out}/{n}"))
def rtt(name):  # "p50 ... p99 ..." in microseconds, from either client
    t = open(f"{out}/{name}").read()
    g = lambda k: float(re.search(k + r"\D*([0-9.]+)", t).group(1))
    return g("p50"), g("p99")
bench = {b["run_name"]: b for b in J("ours_bench.json")["benchmarks"] if b.get("aggregate_name") == "median"}
def med_us(name):
    b = bench[name]
    scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3}[b["time_unit"]]
    return b["real_time"] * scale, b["cpu_time"] * scale
rows = []
for m in ("fcnn", "transformer"):
    t = J(f"torch_{m}.json")["mean_train_s_per_epoch_2_to_N"]
    o = J(f"ours_{m}.json")
    rows.append((f"{m} training, s/epoch ({o['train_rows']} rows)", t, o["s_per_epoch"], "s"))
for m, bname in (("fcnn", "BM_InferFcnn/plan:1"), ("transformer", "BM_InferTransformer/plan:1/context:1")):
    lat = J(f"torch_lat_{m}.json")
    real, cpu = med_us(bname)
    rows.append((f"{m} predict one sample, eager (ours: wall / cpu {cpu:.1f})", lat["eager_b1"]["median_us"], real, "us"))
    rows.append((f"{m} predict one sample, traced", lat["jit_trace_b1"]["median_us"], real, "us"))
for busy in (50, 0):
    for m in ("fcnn", "transformer"):
        tp50, tp99 = rtt(f"torch_rtt_{m}.txt")
        op50, op99 = rtt(f"ours_rtt_{m}_busy{busy}.txt")
        rows.append((f"{m} loopback round trip p50 (--busy-poll {busy})", tp50, op50, "us"))
        rows.append((f"{m} loopback round trip p99 (--busy-poll {busy})", tp99, op99, "us"))
    for mode, what in (("blocking", "16 blocking client threads"), ("loop", "1 event-loop client"),
                       ("spin", "1 spinning event-loop client")):
        _, o16 = rtt(f"ours_rtt16_{mode}_busy{busy}.txt")
        rows.append((f"fcnn 16 clients p99, {what} (--busy-poll {busy})", float("nan"), o16, "us"))
fp50, fp99 = rtt("floor_rtt.txt")
rows.append(("transport floor (no model), 1 client, round trip p50", float("nan"), fp50, "us"))
rows.append(("transport floor (no model), 1 client, round trip p99", float("nan"), fp99, "us"))
for mode, what in (("blocking", "16 blocking client threads"), ("loop", "1 event-loop client"),
                   ("spin", "1 spinning event-loop client")):
    _, f16 = rtt(f"floor_rtt16_{mode}.txt")
    rows.append((f"transport floor (no model), 16 clients p99, {what}", float("nan"), f16, "us"))
for name in sorted(n for n in bench if n.startswith("BM_TrainEpoch")):
    real, cpu = med_us(name)
    rows.append((f"{name} (10,000 rows, ms; cpu {cpu/1e3:.0f})", float("nan"), real / 1e3, "ms"))
print(f"\n{'figure':70s} {'PyTorch':>10s} {'ours':>10s} {'ratio':>7s}")
for name, t, o, unit in rows:
    ratio = t / o if t == t and o > 0 else float("nan")
    print(f"{name:70s} {t:10.4g} {o:10.4g} {ratio:7.2f}  {unit}")
EOF
