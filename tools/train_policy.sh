#!/usr/bin/env bash
# Maintainer script: trains the shipped policy with the terrain-following preset on the bundled
# map, copies the best validation checkpoint's policy file, its config and its training curve into
# python/rfppo/data/, and evaluates it (behind the safety filter, as PolicyController flies it,
# and bare) against IFDS on the 100 test seeds (Scenario.paper 1000000-1000099).
#   bash tools/train_policy.sh [--seed N] [--total-steps N]   (8 M steps: ~45 min on the 2-core VM beside a second run)
#   bash tools/train_policy.sh --from DIR                     ship the run already in DIR
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh >/dev/null
out=runs/policy
if [ "${1:-}" = "--from" ]; then
  out=$2
else
  start=$(date +%s)
  .venv/bin/rfppo-train --preset terrain-following --out "$out" --quiet "$@"
  wall=$(( $(date +%s) - start ))
  echo "training wall time: ${wall} s" | tee "$out/wall_time.txt"
fi
data=python/rfppo/data
cp "$out/best.policy.safetensors" "$data/policy.safetensors"  # the policy file (rfppo-policy/1)
cp "$out/config.yaml" "$data/policy_config.yaml"
cp "$out/progress.jsonl" "$data/policy_training.jsonl"
.venv/bin/pip install -q --no-build-isolation --config-settings=build-dir=build/py . >/dev/null  # ship the new files
.venv/bin/rfppo-eval --policy "$data/policy.safetensors" --planners rfppo,rfppo-unfiltered,ifds --scenarios 100 --seed 1000000 \
  --no-html --quiet --out "$out/test_eval"
.venv/bin/python - "$out/test_eval/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))["planners"]
for name, p in r.items():
    a = p["aggregate"]
    print(f"{name}: success {a['success_rate']:.2f}, terrain {a['terrain_collisions']}, threat {a['threat_collisions']}, "
          f"median path {a['path_length_km']['median']:.2f} km, median smoothness {a['smoothness']['median']:.5f}")
PY
