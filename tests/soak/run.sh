#!/bin/bash
# run.sh BUILD_DIR [SECONDS] [STREAMS] [OUT_DIR] — the soak (docs/faults.md): oldex-loadgen with
# STREAMS robot streams (default 100), Classify and health checks for SECONDS (default 600)
# against oldex-server, which is killed (-9) and restarted half way.  Passes when no
# acknowledged sequence was lost and none trained twice (every session holds at least what it
# was acknowledged and at most what was sent), the server never crashed on its own, every stream
# finished and Classify and health calls were answered.  Writes to OUT_DIR (default out/soak):
# loadgen.txt (throughput, latency percentiles), rss.csv and rss.svg (the server's memory over
# time), server-1.log and server-2.log.
set -euo pipefail
if [[ $# -lt 1 || $1 == -h || $1 == --help ]]; then
  sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'
  exit $([[ $# -lt 1 ]] && echo 2 || echo 0)
fi
build=$(cd "$1" && pwd)
seconds=${2:-600}
streams=${3:-100}
out=${4:-out/soak}
restart=${RESTART:-kill}  # kill (-9) or term (SIGTERM) for the restart half way
server_bin=$build/server/oldex-server
loadgen=$build/clients/loadgen/oldex-loadgen
rm -rf "$out"
mkdir -p "$out"
out=$(cd "$out" && pwd)

port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
addr=127.0.0.1:$port
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
}
trap cleanup EXIT

# start_server N: oldex-server on $addr, its log in server-N.log; sets server_pid.
start_server() {
  "$server_bin" --listen "$addr" --data-dir "$out/var" >"$out/server-$1.out" 2>"$out/server-$1.log" &
  server_pid=$!
  pids+=("$server_pid")
  echo "$server_pid" >"$out/server.pid"
  for _ in $(seq 1 300); do
    grep -q "^listening on" "$out/server-$1.out" 2>/dev/null && return 0
    kill -0 "$server_pid" 2>/dev/null || { cat "$out/server-$1.log"; echo "soak: server $1 did not start" >&2; exit 1; }
    sleep 0.1
  done
  echo "soak: server $1 did not start in 30 s" >&2
  exit 1
}

start_server 1
echo "soak: $streams streams + Classify for $seconds s against $addr; restart ($restart) at $((seconds / 2)) s"

# The server's RSS every 2 s (whichever server is running), with the time since the start.
(
  start=$EPOCHREALTIME
  echo "seconds,rss_kb,pid" >"$out/rss.csv"
  while true; do
    pid=$(cat "$out/server.pid" 2>/dev/null || true)
    rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
    [[ -n $rss ]] && awk -v a="$start" -v b="$EPOCHREALTIME" -v r="$rss" -v p="$pid" \
      'BEGIN { printf "%.1f,%s,%s\n", b - a, r, p }' >>"$out/rss.csv"
    sleep 2
  done
) &
pids+=($!)

"$loadgen" --server "$addr" --streams "$streams" --duration "$seconds" --classify-rate 200 \
  --health-rate 200 --reconnect --verify --progress-seconds 10 --prefix soak >"$out/loadgen.txt" 2>"$out/loadgen.log" &
loadgen_pid=$!
pids+=("$loadgen_pid")

sleep $((seconds / 2))
if ! kill -0 "$server_pid" 2>/dev/null; then
  echo "soak: FAILED — the server died on its own before the restart" >&2
  tail -20 "$out/server-1.log" >&2
  exit 1
fi
if [[ $restart == kill ]]; then kill -9 "$server_pid"; else kill -TERM "$server_pid"; fi
wait "$server_pid" 2>/dev/null || true
restart_at=$EPOCHREALTIME
start_server 2
awk -v a="$restart_at" -v b="$EPOCHREALTIME" 'BEGIN { printf "soak: restarted in %.2f s\n", b - a }'

loadgen_status=0
wait "$loadgen_pid" || loadgen_status=$?
alive=1
kill -0 "$server_pid" 2>/dev/null || alive=0
kill -TERM "$server_pid" 2>/dev/null || true
wait "$server_pid" 2>/dev/null || true

# The RSS curve as an SVG (no plotting package needed).
/usr/bin/python3 - "$out" <<'PY'
import csv, sys
out = sys.argv[1]
rows = [(float(r["seconds"]), int(r["rss_kb"]) / 1024, r["pid"]) for r in csv.DictReader(open(out + "/rss.csv"))]
if rows:
    w, h, m = 720, 320, 50
    tmax = max(t for t, _, _ in rows) or 1
    ymax = max(v for _, v, _ in rows) * 1.1 or 1
    x = lambda t: m + (w - 2 * m) * t / tmax
    y = lambda v: h - m - (h - 2 * m) * v / ymax
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
             '<rect width="100%" height="100%" fill="white"/>',
             f'<text x="{w/2}" y="20" text-anchor="middle">oldex-server RSS during the soak (MiB)</text>']
    for pid in dict.fromkeys(p for _, _, p in rows):
        pts = " ".join(f"{x(t):.1f},{y(v):.1f}" for t, v, p in rows if p == pid)
        parts.append(f'<polyline fill="none" stroke="#1f77b4" stroke-width="2" points="{pts}"/>')
    for i in range(5):
        v = ymax * i / 4
        parts.append(f'<text x="{m-5}" y="{y(v)+4:.1f}" text-anchor="end">{v:.0f}</text>')
        parts.append(f'<line x1="{m}" x2="{w-m}" y1="{y(v):.1f}" y2="{y(v):.1f}" stroke="#ddd"/>')
    for i in range(5):
        t = tmax * i / 4
        parts.append(f'<text x="{x(t):.1f}" y="{h-m+18}" text-anchor="middle">{t:.0f} s</text>')
    parts.append("</svg>")
    open(out + "/rss.svg", "w").write("\n".join(parts))
    print("soak: RSS %.0f-%.0f MiB (first server), %.0f-%.0f MiB (after the restart); curve in %s/rss.svg" % (
        min(v for _, v, p in rows if p == rows[0][2]), max(v for _, v, p in rows if p == rows[0][2]),
        min([v for _, v, p in rows if p != rows[0][2]] or [0]), max([v for _, v, p in rows if p != rows[0][2]] or [0]), out))
PY
cat "$out/loadgen.txt"
lost=$(sed -n 's/^verify: .* \([0-9]*\) lost, .*$/\1/p' "$out/loadgen.txt")
twice=$(sed -n 's/^verify: .* \([0-9]*\) trained twice$/\1/p' "$out/loadgen.txt")
classified=$(sed -n 's/^classify: \([0-9]*\) ok .*/\1/p' "$out/loadgen.txt")
checked=$(sed -n 's/^health: \([0-9]*\) ok .*/\1/p' "$out/loadgen.txt")
if [[ $loadgen_status != 0 || -z $lost || $lost != 0 || -z $twice || $twice != 0 || $alive != 1 || ${classified:-0} == 0 ||
  ${checked:-0} == 0 ]]; then
  echo "soak: FAILED (loadgen exit $loadgen_status, lost '${lost:-?}', trained twice" \
    "'${twice:-?}', server alive $alive," \
    "Classify answered ${classified:-?}, health checks answered ${checked:-?}); logs in $out" >&2
  tail -5 "$out/loadgen.log" >&2
  exit 1
fi
echo "soak: passed — nothing acknowledged was lost across the restart, nothing trained twice"
