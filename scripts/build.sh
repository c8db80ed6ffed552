#!/usr/bin/env bash
# Configures (once) and builds vmst. Usage: scripts/build.sh [release|debug]
#   release (default): build/, optimized, -Wall -Wextra
#   debug:             build-debug/, AddressSanitizer + UndefinedBehaviorSanitizer
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
kind=${1:-release}
case "$kind" in
  release) dir="$top/build";       args=(-DCMAKE_BUILD_TYPE=Release) ;;
  debug)   dir="$top/build-debug"; args=(-DCMAKE_BUILD_TYPE=Debug -DVMST_SANITIZE=ON) ;;
  *) echo "scripts/build.sh: unknown build kind '$kind' (release or debug)" >&2; exit 2 ;;
esac
"$top/scripts/install-deps.sh"
if [[ ! -f "$dir/CMakeCache.txt" ]]; then
  cmake -S "$top" -B "$dir" "${args[@]}" >/dev/null
fi
cmake --build "$dir" --parallel "$(nproc)"
