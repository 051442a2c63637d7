#!/bin/sh
# make_seeds.sh DATA_DIR MALFORMED_DIR OUT_DIR
# Seeds for fuzz_bvh: each BVH under DATA_DIR cut to its hierarchy plus the
# "Frames:"/"Frame Time:" lines and 3 motion rows (whole files are megabytes and
# would slow every mutation), and every file of the malformed corpus.
set -eu
data=$1 malformed=$2 out=$3
mkdir -p "$out"
find "$data" -name '*.bvh' | while read -r f; do
    name=$(echo "$f" | sed "s|^$data/||; s|/|_|g")
    motion=$(grep -n -m1 '^MOTION' "$f" | cut -d: -f1)
    head -n $((motion + 5)) "$f" > "$out/data_$name"
done
for f in "$malformed"/*.bvh; do
    cp "$f" "$out/malformed_$(basename "$f")"
done
echo "$(ls "$out" | wc -l) seeds in $out"
