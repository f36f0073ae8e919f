#!/usr/bin/env bash
# The main job, for now: build oldexctl and run ITI on the reference data — batch and
# incremental trees, identical to ITI 3.10's — writing the trees (text, DOT, SVG) to out/demo/.
# (The classification server and the telephone-game demo replace this as they land.)
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/clients/oldexctl/oldexctl ] || {
  deploy/install-deps.sh
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
}
ninja -C build -j2 oldexctl >/dev/null
ctl=build/clients/oldexctl/oldexctl
ref=${OLDEX_REFERENCE_DIR:-../shared/reference}/iti-golden
out=out/demo
mkdir -p "$out"

echo "== ITI, batch, on synth300 (9 classes, 30 attributes), tested on its test set"
"$ctl" iti "$ref/synth300/train.data" --test "$ref/synth300/test.data" --tree-out "$out/synth300.txt"
echo
echo "== the same data, one instance at a time in a shuffled order"
"$ctl" iti "$ref/synth300/train.data" --incremental --shuffle 42 --tree-out "$out/synth300-incremental.txt"
if cmp -s "$out/synth300.txt" "$out/synth300-incremental.txt"; then
  echo "incremental tree == batch tree (byte-identical)"
else
  echo "incremental tree differs from the batch tree" >&2; exit 1
fi
if cmp -s "$out/synth300.txt" "$ref/synth300/expected_tree.txt"; then
  echo "batch tree == ITI 3.10's tree (reference/iti-golden/synth300/expected_tree.txt)"
fi
echo
echo "== Pima diabetes, chunks of 50 (as OLDEX iterations arrive); tree drawn with Graphviz"
"$ctl" iti "$ref/pima/pima.data" --incremental --chunk 50 --tree-out "$out/pima.dot"
dot -Tsvg "$out/pima.dot" -o "$out/pima.svg"
echo
echo "written: $(ls "$out" | tr '\n' ' ')"
