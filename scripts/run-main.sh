#!/usr/bin/env bash
# The main job: install what is missing, configure, build, then run a virtual experiment on
# the embedded default sample. Extra arguments go to `vmst run`.
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$top/scripts/build.sh" release
cd "$top"
if ./build/vmst --help | grep -qE '^  run '; then
  exec ./build/vmst run protocols/short.yaml -o out/short "$@"
fi
# Until the instrument exists (issue 6) the smallest thing that does exist runs instead.
echo "vmst: the instrument (vmst run) is not built yet; showing what exists:" >&2
./build/vmst --version
./build/vmst --help
