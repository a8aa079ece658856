#!/usr/bin/env bash
# Compiles apps/unity's plain C# classes with Mono's mcs into a console client and runs it against
# a real handretarget-predict server:
#   1. every reply for known inputs (NaN, Inf and out-of-range ones included) equals
#      `handretarget-predict csv` on the same inputs, bit for bit, over protocol v1 and v2 (with the
#      status bytes the inputs call for), and a v2 client falls back to v1 against a v1-only server;
#      the server's --record files of those connections read back with GloveRecording;
#   2. the CSV the client logs with GloveCsvFormat is read by `handretarget-train eval`, which finds
#      the model's own predictions again (MAE ~ 0: schema, column order and number format agree);
#   3. GloveClientLoop started with no server retries with back-off, connects when the server
#      comes up, and reconnects after the server is stopped and restarted on the same port.
# Also type-checks the MonoBehaviours against a compile-only UnityEngine stand-in.
# usage: mono_client_test.sh PREDICT_BIN TRAIN_BIN MODEL WORK_DIR SOURCE_DIR
# Exit 77 (ctest SKIP_RETURN_CODE) with "SKIPPED: ..." when mcs or mono is missing.
set -euo pipefail
PREDICT=$1 TRAIN=$2 MODEL=$3 WORK=$4 SRC=$5
for tool in mcs mono; do
  if ! command -v "$tool" >/dev/null; then
    echo "SKIPPED: $tool not found (Debian: apt-get install mono-mcs mono-runtime)"
    exit 77
  fi
done
rm -rf "$WORK"
mkdir -p "$WORK"
cd "$WORK"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT

RUNTIME="$SRC/apps/unity/Runtime"
mcs -warn:4 -warnaserror -out:client.exe "$RUNTIME/GloveProtocolClient.cs" "$RUNTIME/GloveCsvFormat.cs" "$RUNTIME/GloveRecording.cs" \
  "$SRC/tests/unity/ConsoleClient.cs"
# System.Numerics(.Vectors): Vector4, used by the in-process model runtime (HandRetargetNetwork.cs).
mcs -warn:4 -warnaserror -target:library -r:System.Numerics.dll -r:System.Numerics.Vectors.dll -out:unity-scripts.dll \
  "$SRC/tests/unity/UnityEngineStub.cs" "$RUNTIME"/*.cs "$RUNTIME"/Components/*.cs
echo "compiled client.exe and the MonoBehaviours"

# Known inputs: a grid, then the cases the server's input policy handles.
{
  echo "TimeStamp,ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction"
  awk 'BEGIN { for (i = 0; i < 40; ++i) printf "%g,%.6g,%.6g,%.6g,%.6g\n", i * 0.05, (i % 5) / 4, (i % 7) / 6, (i % 3) / 2, (i % 11) / 10 }'
  echo "2.0,NaN,0.5,Infinity,0.25"
  echo "2.05,-1,2,1e30,-Infinity"
  echo "2.1,0.3,NaN,0.6,NaN"
  echo "2.15,1.5e-45,0.999999,0.000001,1"
} > inputs.csv
"$PREDICT" csv --model "$MODEL" --in inputs.csv --out expected.csv

# Starts a server (port $1, 0 = any) in the background; sets SERVER_PID and PORT.
start_server() {
  : > "server$2.out"
  "$PREDICT" serve --model "$MODEL" --port "$1" ${RECORD:+--record "$RECORD"} > "server$2.out" 2> "server$2.err" &
  SERVER_PID=$!
  pids+=("$SERVER_PID")
  for _ in $(seq 600); do
    if grep -q "listening on" "server$2.out"; then
      PORT=$(sed -n 's/.*listening on [^ ]* port \([0-9]*\).*/\1/p' "server$2.out")
      return 0
    fi
    if ! kill -0 "$SERVER_PID" 2>/dev/null; then break; fi
    sleep 0.05
  done
  echo "server did not start:"; cat "server$2.err"; exit 1
}
stop_server() {
  kill -TERM "$SERVER_PID"
  wait "$SERVER_PID" || { echo "server exited non-zero after SIGTERM"; exit 1; }
}

RECORD="$WORK/sessions" start_server 0 1
echo "server on port $PORT, recording to $WORK/sessions"
timeout 60 mono client.exe check --port "$PORT" --inputs inputs.csv --expected expected.csv --log logged.csv
# Protocol v2 on the same server (a left hand, no other option): the same replies, with status bytes.
timeout 60 mono client.exe check --port "$PORT" --inputs inputs.csv --expected expected.csv --log logged-v2.csv --v2 left
# Protocol v2 against a v1-only server: falls back to v1.
timeout 60 mono client.exe fallback --expected expected.csv
# The server's recordings of those two connections (v1: side unspecified; v2: left) read back with
# GloveRecording, what RecordedGloveInput plays. They are complete once the server has stopped.
kill -TERM "$SERVER_PID"; wait "$SERVER_PID" || { echo "server exited non-zero after SIGTERM"; exit 1; }
start_server "$PORT" 1b
for side in unspecified left; do
  rec=$(ls "$WORK"/sessions/*-"$side"-*.csv)
  timeout 60 mono client.exe recording --file "$rec" --inputs inputs.csv
done

"$TRAIN" eval --model "$MODEL" --data logged.csv --metrics eval.json > eval.out
mae=$(tr -d ' \n' < eval.json | sed -n 's/.*"mae_deg":\([-0-9.eE+]*\).*/\1/p')
echo "handretarget-train eval on the client's log: mae_deg $mae"
awk -v m="$mae" 'BEGIN { exit !(m != "" && m + 0 < 1e-3) }' || { echo "expected mae_deg < 1e-3"; exit 1; }

# Reconnect: the loop starts while nothing listens on PORT.
stop_server
timeout 150 mono client.exe loop --port "$PORT" --expected expected.csv > loop.out 2> loop.err &
LOOP_PID=$!
pids+=("$LOOP_PID")
for _ in $(seq 600); do grep -q RETRYING loop.out && break; sleep 0.1; done
grep -q RETRYING loop.out || { echo "loop never tried to connect:"; cat loop.out loop.err; exit 1; }
start_server "$PORT" 2
for _ in $(seq 600); do grep -q RESTART-NOW loop.out && break; sleep 0.1; done
grep -q RESTART-NOW loop.out || { echo "loop never connected:"; cat loop.out loop.err; exit 1; }
stop_server
sleep 0.5
start_server "$PORT" 3
if ! wait "$LOOP_PID"; then echo "loop client failed:"; cat loop.out loop.err; exit 1; fi
cat loop.out
stop_server
echo "mono client test passed"
