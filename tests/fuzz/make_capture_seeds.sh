#!/bin/sh
# make_capture_seeds.sh SOURCE_DIR OUT_DIR
# Seeds for fuzz_tracks (OUT_DIR/tracks/) and fuzz_board (OUT_DIR/board/): the
# hand-made cases and past findings in tests/fuzz/regressions/<name>/ plus the
# tree's board files.
set -eu
src=$1 out=$2
for name in tracks board; do
    mkdir -p "$out/$name"
    cp "$src/tests/fuzz/regressions/$name"/* "$out/$name/"
done
for f in "$src"/data-synthetic/boards/*.json; do cp "$f" "$out/board/tree-$(basename "$f")"; done
for name in tracks board; do
    echo "$name: $(ls "$out/$name" | wc -l) seeds in $out/$name"
done
