#!/usr/bin/env bash
# Set up (fast when already done), then the main job: a short local eNEAT training run.
# Arguments go to `eneat train`: `bash scripts/main.sh --generations 20`.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
exec .venv/bin/eneat train --config config/nc_eneat.yaml --generations 5 --run-dir runs/quickstart "$@"
