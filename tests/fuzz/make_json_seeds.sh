#!/bin/sh
# make_json_seeds.sh SOURCE_DIR OUT_DIR
# Seeds for the JSON and canonical-BVH fuzzers, one folder per harness
# (OUT_DIR/<name>/): the real files of the tree that parser reads (scenes, the
# docs' example shape sets, parameter files, rig maps and edits) plus everything
# in tests/fuzz/regressions/<name>/ (hand-made edge cases, files made by
# `poise synth` / `poise pose` / `poise sets --show`, and past findings).
# fuzz_rigmap's first byte picks its clip (0 canonical, 1 CMU): the docs' CMU
# map is given both.
set -eu
src=$1 out=$2
for name in rig layout scene shape_set shape_params rigmap canonical_bvh edit; do
    mkdir -p "$out/$name"
    cp "$src/tests/fuzz/regressions/$name"/* "$out/$name/"
done
for f in "$src"/data-synthetic/scenes/*.json; do cp "$f" "$out/scene/tree-$(basename "$f")"; done
for f in "$src"/docs/examples/shape-*.json; do cp "$f" "$out/shape_set/tree-$(basename "$f")"; done
for f in "$src"/docs/examples/params-*.json; do cp "$f" "$out/shape_params/tree-$(basename "$f")"; done
for f in "$src"/docs/examples/edits/*.json; do cp "$f" "$out/edit/tree-$(basename "$f")"; done
for f in "$src"/docs/examples/rigmap-*.json; do
    { printf 0; cat "$f"; } > "$out/rigmap/tree-canonical-$(basename "$f")"
    { printf 1; cat "$f"; } > "$out/rigmap/tree-cmu-$(basename "$f")"
done
for name in rig layout scene shape_set shape_params rigmap canonical_bvh edit; do
    echo "$name: $(ls "$out/$name" | wc -l) seeds in $out/$name"
done
