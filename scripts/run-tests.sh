#!/usr/bin/env bash
# The whole test suite: install what is missing, configure, build, run ctest.
# Usage: scripts/run-tests.sh [release|debug] [extra ctest arguments]
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
kind=${1:-release}; shift || true
"$top/scripts/build.sh" "$kind"
dir="$top/build"; [[ "$kind" == debug ]] && dir="$top/build-debug"
ctest --test-dir "$dir" --output-on-failure --parallel "$(nproc)" "$@"
