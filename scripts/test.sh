#!/usr/bin/env bash
# The whole test suite: set-up (packages, npm, build into build/), then every
# ctest test (unit, cli, clients). This is the test command the README gives and
# the one .ci/run calls.
#
#   scripts/test.sh [extra ctest arguments...]     e.g. scripts/test.sh -L unit
#
# Environment: as scripts/setup.sh (POISE_CMAKE_ARGS, POISE_BUILD_DIR, POISE_JOBS);
# CI=true turns a missing client (Node.js, three, Blender) from a skip into a failure.
set -euo pipefail
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${POISE_BUILD_DIR:-build}"
case "$build" in /*) ;; *) build="$src/$build" ;; esac

"$src/scripts/setup.sh"
ctest --test-dir "$build" --output-on-failure -j "${POISE_TEST_JOBS:-2}" "$@"
