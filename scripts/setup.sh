#!/usr/bin/env bash
# Set-up: installs everything poise needs on Debian 12, then configures and builds.
#
#   scripts/setup.sh [extra CMake arguments...]
#
# 1. Debian packages (apt-get, as root or through sudo). Tools that are already on
#    PATH (a compiler, cmake, pkg-config, git, node, npm, blender, ...) are used as
#    they are; libraries are checked with dpkg-query. When nothing is missing the
#    apt step is skipped without touching the network, so a re-run is fast.
# 2. The npm package `three` (three.js BVHLoader, for the client tests) into
#    tests/clients/node_modules, exactly as pinned by tests/clients/package-lock.json.
# 3. CMake configure + build into build/ (Release unless CMAKE_BUILD_TYPE is given).
#
# Environment:
#   POISE_BUILD_DIR    build directory (default: build, relative to the project)
#   POISE_CMAKE_ARGS   extra CMake arguments (word-split), e.g. -DPOISE_WERROR=ON
#   POISE_JOBS         parallel build jobs (default: number of cores)
#   POISE_SKIP_BUILD=1 install dependencies only
# Idempotent: every step checks before it acts. Exits non-zero on any failure.
set -euo pipefail

src="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${POISE_BUILD_DIR:-build}"
case "$build" in /*) ;; *) build="$src/$build" ;; esac
jobs="${POISE_JOBS:-$(nproc 2>/dev/null || echo 2)}"

say() { printf 'setup: %s\n' "$*" >&2; }
die() {
    printf 'setup: error: %s\n' "$*" >&2
    exit 1
}

# ---- 1. Debian packages -------------------------------------------------------
# Each line: a check, then the Debian package that satisfies it.
#   cmd:NAME  satisfied when the command NAME is on PATH (use what is there)
#   pkg:NAME  satisfied when the Debian package NAME is installed
#   file:PATH satisfied when PATH is an executable file
# Why each is needed: docs/building.md.
requirements=(
    "cmd:cc build-essential"    # C compiler, make, libc headers
    "cmd:c++ build-essential"   # C++ compiler for the OpenCV and Ceres bridges
    "cmd:make build-essential"
    "cmd:cmake cmake"
    "cmd:pkg-config pkg-config" # finds jansson
    "cmd:git git"
    "pkg:ca-certificates ca-certificates" # https for npm and git
    "pkg:libapriltag-dev libapriltag-dev"
    "pkg:libceres-dev libceres-dev"
    "pkg:libopencv-dev libopencv-dev"
    "pkg:libjansson-dev libjansson-dev"
    "cmd:clang clang"                     # libFuzzer harness (POISE_FUZZ)
    "pkg:libclang-rt-14-dev libclang-rt-14-dev" # libFuzzer + sanitizer runtimes for clang
    "cmd:clang-format clang-format"       # the repo's .clang-format
    "cmd:ffmpeg ffmpeg"                   # inspecting/encoding rendered videos
    "cmd:node nodejs"                     # three.js client test (plain Node, no DOM)
    "cmd:npm npm"                         # installs the pinned `three`
    "cmd:blender blender"                 # Blender's BVH importer client test
    "file:/usr/bin/python3 python3"       # the CLI tests read JSON reports with Debian's Python
)

installed_pkg() {
    [ "$(dpkg-query -W -f='${db:Status-Abbrev}' "$1" 2>/dev/null)" = "ii " ]
}

missing=()
for req in "${requirements[@]}"; do
    check="${req%% *}" pkg="${req#* }"
    case "$check" in
    cmd:*) command -v "${check#cmd:}" >/dev/null 2>&1 && continue ;;
    pkg:*) installed_pkg "${check#pkg:}" && continue ;;
    file:*) [ -x "${check#file:}" ] && continue ;;
    esac
    case " ${missing[*]-} " in *" $pkg "*) ;; *) missing+=("$pkg") ;; esac
done

if [ ${#missing[@]} -eq 0 ]; then
    say "Debian packages: all present"
else
    say "Debian packages to install: ${missing[*]}"
    command -v apt-get >/dev/null 2>&1 || die "apt-get not found: this set-up expects Debian 12"
    if [ "$(id -u)" -eq 0 ]; then
        as_root=()
    elif command -v sudo >/dev/null 2>&1; then
        as_root=(sudo)
    else
        die "run as root (or install sudo): need to apt-get install ${missing[*]}"
    fi
    apt=("${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600)
    "${apt[@]}" update
    "${apt[@]}" install -y --no-install-recommends "${missing[@]}"
fi

# ---- 2. three.js for the client tests -----------------------------------------
clients="$src/tests/clients"
if [ -f "$clients/package-lock.json" ]; then
    want="$(node -e 'const l = require(process.argv[1]);
        process.stdout.write(l.packages["node_modules/three"].version)' "$clients/package-lock.json")"
    have="$(node -e 'try { process.stdout.write(require(process.argv[1]).version) } catch (e) {}' \
        "$clients/node_modules/three/package.json")"
    if [ "$want" = "$have" ]; then
        say "npm: three $have present"
    else
        say "npm: installing three $want into tests/clients/node_modules"
        (cd "$clients" && npm ci --no-audit --no-fund --loglevel=error)
    fi
fi

# ---- 3. configure and build ---------------------------------------------------
if [ "${POISE_SKIP_BUILD:-0}" = 1 ]; then
    say "POISE_SKIP_BUILD=1: not building"
    exit 0
fi
# shellcheck disable=SC2086 # POISE_CMAKE_ARGS is a list of arguments on purpose
cmake -S "$src" -B "$build" ${POISE_CMAKE_ARGS:-} "$@"
cmake --build "$build" -j "$jobs"
say "built into $build"
