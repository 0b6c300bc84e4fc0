#!/usr/bin/env bash
# Set up (tools/setup.sh), then run the main job on the bundled default map. For now: load
# the Pyrenees SRTM map into its local metric frame, print its summary and draw a hillshade.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
out=runs/demo
mkdir -p "$out"
.venv/bin/rfppo-terrain --png "$out/hillshade.png" | tee "$out/terrain_summary.json"
echo
echo "summary: $out/terrain_summary.json"
echo "hillshade: $out/hillshade.png"
