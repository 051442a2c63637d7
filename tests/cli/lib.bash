# Shared set-up of the CLI tests (sourced, not a test itself: ctest runs *.sh).
#   source "$(dirname "${BASH_SOURCE[0]}")/lib.bash" NAME
# gives POISE (the binary), DATA (../shared/data), SRC (the source tree), PY
# (Debian's Python, for reading JSON reports), a fresh scratch directory T, and
# the counters `checks`/`fails` with ok (count a check) and fail MESSAGE.
set -u
POISE=${POISE_BIN:?run through ctest}
DATA=${POISE_DATA:?}
SRC=${POISE_SOURCE_DIR:?}
T=${POISE_TMP:?}/${1:?lib.bash needs the test name}
PY=/usr/bin/python3
rm -rf "$T" && mkdir -p "$T"
fails=0
checks=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
ok() { checks=$((checks + 1)); }
