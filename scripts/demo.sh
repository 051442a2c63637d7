#!/usr/bin/env bash
# The main job, end to end, on a real clip: set-up (packages + build), then
# `poise info` on a Bandai Namco walk, `poise convert` of it, and `poise info` on
# what we wrote. Output goes to out/demo/ (git-ignored).
#
#   scripts/demo.sh [CLIP.bvh]
#
# POISE_DATA: third-party data (default ../shared/data beside the project).
set -euo pipefail
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${POISE_BUILD_DIR:-build}"
case "$build" in /*) ;; *) build="$src/$build" ;; esac
data="${POISE_DATA:-$src/../shared/data}"
clip="${1:-$data/bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/dataset-1_walk_normal_001.bvh}"
out="$src/out/demo"

"$src/scripts/setup.sh"
poise="$build/tools/poise"
mkdir -p "$out"
run() {
    printf '\n$ poise %s\n' "$*"
    "$poise" "$@"
}
run info "$clip"
run convert "$clip" -o "$out/$(basename "$clip")"
run info "$out/$(basename "$clip")"
printf '\ndemo: wrote %s\n' "$out/$(basename "$clip")"
