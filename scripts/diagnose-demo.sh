#!/usr/bin/env bash
# The discrepancy workflow's demonstration in one command: build, hide a lower-piston drag of
# 0.25 in a measured session (tiny preset), and diagnose it against the model; about 5 minutes on
# 2 cores once built. Writes out/demo-DATE-TIME/{drag,drag.sealed.json,drag-diagnose/}; the
# diagnosis's report.json, observables.png and discrepancy_map.png are in drag-diagnose/.
# Extra arguments go to `vmst diagnose` (for instance --threads 1).
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$top/scripts/build.sh" release
cd "$top"
demo="out/demo-$(date +%Y%m%d-%H%M%S)"
mkdir -p "$demo"
./build/vmst hide protocols/diagnose_tiny.yaml --preset tiny --effect "lower_piston_drag:fraction=0.25" -o "$demo/drag"
./build/vmst diagnose "$demo/drag" --preset tiny -o "$demo/drag-diagnose" \
    --candidates lower_piston_drag,rotation_axis_misalignment,wall_friction,detector_blur,centre_of_rotation "$@"
echo "vmst: hidden in $demo/drag.sealed.json, diagnosis in $demo/drag-diagnose" >&2
