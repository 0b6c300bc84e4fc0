#!/usr/bin/env bash
# Set up (tools/setup.sh), then the main job on the bundled default map: rfppo-eval flies the
# shipped RFPPO policy, the IFDS baseline and the global RRT* baseline on 10 test scenarios of
# the paper (Scenario.paper seeds 1000000-1000009) and writes the comparison table, the paper's
# figures and an interactive 3-D view into runs/demo/; then the C-130-class policy and IFDS on
# three of that class's scenarios, judged by JSBSim (runs/demo/medium-transport/).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
out=runs/demo
curve=$(.venv/bin/python -c "from rfppo.policy import shipped_training_log; print(shipped_training_log())")
.venv/bin/rfppo-eval --scenarios 10 --seed 1000000 --planners rfppo,ifds,rrt --out "$out" \
  --training-log "shipped policy=$curve"
# The C-130 class (medium-transport): its shipped policy and IFDS on three of its scenarios (the
# class's air-defence sites, Scenario.generate), every flight also flown by JSBSim's C130.
echo
echo "== medium-transport (C-130 class), flown by JSBSim too"
.venv/bin/rfppo-eval --aircraft medium-transport --scenarios 3 --seed 1000000 --planners rfppo,ifds --fly \
  --no-html --out "$out/medium-transport"
echo
echo "table:   $out/report.md (all numbers: $out/report.json)"
echo "figures: $out/fig3_overview.png, fig4ab_altitude_clearance.png, fig4cd_angles.png,"
echo "         fig5a_actions.png, fig5b_decision_time.png, fig6b_threat_distance.png, fig8_training.png"
echo "3-D:     $out/flight.html (open in a browser; works offline)"
echo "C-130:   $out/medium-transport/report.md (with JSBSim's verdict on every flight)"
