#!/usr/bin/env bash
# Set up (tools/setup.sh), then run the main job on the bundled default map. For now: load
# the Pyrenees SRTM map into its local metric frame (summary + hillshade), then fly the IFDS
# baseline across the mountains on the paper's scenario (metrics + overhead view).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
out=runs/demo
mkdir -p "$out"
.venv/bin/rfppo-terrain --png "$out/hillshade.png" | tee "$out/terrain_summary.json"
.venv/bin/rfppo-fly --seed 0 --png "$out/ifds_flight.png" --save-scenario "$out/scenario.json" \
  | tee "$out/ifds_flight.json"
echo
echo "terrain summary: $out/terrain_summary.json"
echo "hillshade:       $out/hillshade.png"
echo "IFDS flight:     $out/ifds_flight.json, $out/ifds_flight.png (scenario: $out/scenario.json)"
