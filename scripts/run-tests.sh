#!/usr/bin/env bash
# The whole test suite: install what is missing, configure, build, run ctest.
# Usage: scripts/run-tests.sh [release|debug] [extra ctest arguments]
#   debug: the same suite under AddressSanitizer + UBSan (build-debug/); any sanitizer report
#   fails its test (ASan and LeakSanitizer abort, UBSan is built not to recover), and the
#   suite's wall time is printed at the end.
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
kind=${1:-release}; shift || true
"$top/scripts/build.sh" "$kind"
dir="$top/build"
if [[ "$kind" == debug ]]; then
  dir="$top/build-debug"
  export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}"
  export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
  start=$(date +%s)
  status=0
  ctest --test-dir "$dir" --output-on-failure --parallel "$(nproc)" --timeout 3600 "$@" || status=$?
  echo "vmst: debug suite (ASan + UBSan) took $(( $(date +%s) - start )) s" >&2
  exit "$status"
fi
ctest --test-dir "$dir" --output-on-failure --parallel "$(nproc)" "$@"
