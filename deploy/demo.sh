#!/usr/bin/env bash
# The main job: the imitation game of the paper (Fig. 1) run for real on this machine.
#
# It installs what is missing (Debian 12 packages), builds, starts oldex-server on the embedded
# store (one SQLite file under $out/var), starts two virtual robots (oldex-robotd --virtual:
# each drives an RCB-1 board emulator on a pseudo-terminal and sees its teacher through its own
# virtual camera), and runs the chain for 20 repetitions of the nine behaviours with robot r2
# losing its elbow at repetition 10.  Context events print as they happen; then the contexts,
# their trees (DOT, and SVG when Graphviz is present), classification per configuration and a
# summary are written to out/demo/.  The web console (oldex-web) serves the page while the
# chain runs; its URL is printed first.  The server runs with tokens (--auth): the page starts or
# stops chains with the admin token in $out/var/admin.token, pasted into it.  Everything it
# started is stopped on exit, also on Ctrl-C; with --keep it all stays up until Ctrl-C.
#
# Environment: OLDEX_DEMO_OUT (default out/demo), OLDEX_DEMO_REPETITIONS (20),
# OLDEX_DEMO_TIME_SCALE (8: the virtual robots run 8x faster than real time), OLDEX_DEMO_RULE
# (evidence, the default, or paper: OLDEX's rule, docs/oldex.md), OLDEX_DEMO_WEB (the console's
# HOST:PORT, 127.0.0.1:8080; a free port when that one is taken).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -f build/CMakeCache.txt ]; then
  deploy/install-deps.sh
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
fi
keep=false
for arg in "$@"; do
  case "$arg" in
    --keep) keep=true ;;
    -h|--help) sed -n '2,/^set -euo/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0 ;;
    *) echo "demo.sh: unknown argument '$arg' (--keep, --help)" >&2; exit 2 ;;
  esac
done
echo "== building oldex-server, oldex-robotd, oldexctl, oldex-web"
cmake --build build -j2 --target oldex-server oldex-robotd oldexctl oldex-web >/dev/null

out=${OLDEX_DEMO_OUT:-out/demo}
reps=${OLDEX_DEMO_REPETITIONS:-20}
scale=${OLDEX_DEMO_TIME_SCALE:-8}
rule=${OLDEX_DEMO_RULE:-evidence}
damage_at=$(( reps / 2 ))
rm -rf "$out"
mkdir -p "$out"
ctl=build/clients/oldexctl/oldexctl
pids=()
cleanup() {
  trap - EXIT INT TERM
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT
trap 'echo; echo "interrupted; stopping"; exit 130' INT TERM

build/server/oldex-server --listen 127.0.0.1:0 --data-dir "$out/var" --auth >"$out/server.out" 2>"$out/server.log" &
pids+=($!)
for _ in $(seq 100); do
  grep -q '^listening on ' "$out/server.out" 2>/dev/null && break
  kill -0 "${pids[0]}" 2>/dev/null || { cat "$out/server.log" >&2; exit 1; }
  sleep 0.1
done
address=$(sed -n 's/^listening on //p' "$out/server.out")
[ -n "$address" ] || { echo "oldex-server did not start; see $out/server.log" >&2; exit 1; }
export OLDEX_SERVER=$address
# The admin token the server made for this store: oldexctl and the robots send it.
OLDEX_TOKEN=$(cat "$out/var/admin.token")
export OLDEX_TOKEN
echo "== oldex-server on $address (store $out/var/oldex.db, tokens on; admin token in $out/var/admin.token)"

# The web console reads with a reader token of its own; writes need the token the user pastes.
"$ctl" token create --role reader --description "demo console" --out "$out/console.token" >/dev/null
start_web() {
  env -u OLDEX_TOKEN build/clients/web/oldex-web --listen "$1" --token-file "$out/console.token" >"$out/web.out" 2>"$out/web.log" &
  pids+=($!)
  local pid=$!
  for _ in $(seq 100); do
    grep -q '^listening on ' "$out/web.out" 2>/dev/null && return 0
    kill -0 "$pid" 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}
start_web "${OLDEX_DEMO_WEB:-127.0.0.1:8080}" || start_web 127.0.0.1:0 ||
  { echo "oldex-web did not start; see $out/web.log" >&2; exit 1; }
console=$(sed -n 's/^listening on //p' "$out/web.out")
echo "== web console: $console/#demo (paste the admin token to start or stop chains from it)"

"$ctl" create demo --rule "$rule"
for r in r1 r2; do
  build/robotd/oldex-robotd run --virtual --robot-id "$r" --session demo --server "$address" \
    --time-scale "$scale" 2>"$out/$r.log" &
  pids+=($!)
done
for i in $(seq 101); do
  [ "$("$ctl" robots -o json | grep -c '"robot_id"')" -ge 2 ] && break
  [ "$i" -le 100 ] || { echo "the robots did not connect; see $out/r1.log, $out/r2.log" >&2; exit 1; }
  sleep 0.1
done
"$ctl" robots
echo
echo "== the chain: $reps repetitions of the nine behaviours, r1 and r2 in turn; r2 loses its elbow (theta3) at repetition $damage_at"
"$ctl" chain start demo --robots r1,r2 --repetitions "$reps" --damage "r2:theta3@$damage_at" >/dev/null
"$ctl" events demo --follow --until-chain-ends | tee "$out/events.txt"
echo
"$ctl" chain status demo | tee "$out/chain.txt"
echo
echo "== contexts"
"$ctl" contexts demo | tee "$out/contexts.txt"
"$ctl" contexts demo -o json >"$out/contexts.json"
for id in $(sed -n 's/^ *"id": *\([0-9]*\).*/\1/p' "$out/contexts.json"); do
  "$ctl" tree demo "$id" --format dot --out "$out/context-$id.dot"
  "$ctl" tree demo "$id" --format text --out "$out/context-$id.txt"
  if command -v dot >/dev/null; then dot -Tsvg "$out/context-$id.dot" -o "$out/context-$id.svg"; fi
done
first_elbowless=$(awk '$2 == "configuration" {print $1; exit}' "$out/contexts.txt")
if [ -n "$first_elbowless" ]; then
  echo
  echo "== what the elbow's loss changed: context $((first_elbowless - 1)) vs $first_elbowless"
  "$ctl" diff demo "$((first_elbowless - 1))" "$first_elbowless" | tee "$out/diff.txt"
fi

echo
echo "== classification: fresh performances of the nine behaviours, with and without an elbow"
build/clients/oldexctl/oldexctl simulate --seed 99 --repetitions 1 --instances 3 --out "$out/fresh.csv"
cut -d, -f1-19 "$out/fresh.csv" >"$out/fresh-no-elbow.csv"
"$ctl" classify demo "$out/fresh.csv" >"$out/classify.txt"
"$ctl" classify demo "$out/fresh-no-elbow.csv" >"$out/classify-no-elbow.txt"
"$ctl" classify demo "$out/fresh.csv" --context 0 >"$out/classify-context0.txt"
"$ctl" classify demo "$out/fresh.csv" --best-context >"$out/classify-best.txt"
ctx() { awk 'NR > 1 && NF == 5 {print $5}' "$1" | sort -u | tr '\n' ' '; }
summary() { tail -n 1 "$1"; }
{
  echo "oldex demo — $(date -u +%Y-%m-%dT%H:%M:%SZ), $reps repetitions, r2 loses theta3 at $damage_at"
  echo
  cat "$out/chain.txt"
  echo
  cat "$out/contexts.txt"
  echo
  echo "classification of fresh performances (template + Table I noise, repetition 0):"
  echo "  with elbow, by configuration {theta2,theta3} (context $(ctx "$out/classify.txt")): $(summary "$out/classify.txt")"
  echo "  without elbow, by configuration {theta2} (context $(ctx "$out/classify-no-elbow.txt")): $(summary "$out/classify-no-elbow.txt")"
  echo "  with elbow, context 0 (before any drift): $(summary "$out/classify-context0.txt")"
  echo "  with elbow, the most confident context of {theta2,theta3} per sequence (context $(ctx "$out/classify-best.txt")): $(summary "$out/classify-best.txt")"
} >"$out/summary.txt"
echo
cat "$out/summary.txt" | tail -n 5
echo
echo "written to $out/: summary.txt, events.txt, chain.txt, contexts, context-N.{dot,txt$(command -v dot >/dev/null && echo ,svg)}, logs"
if $keep; then
  echo
  echo "== --keep: the server, the robots and the console stay up; console at $console/#demo; Ctrl-C stops them"
  wait
fi
