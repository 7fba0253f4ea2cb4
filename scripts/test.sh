#!/usr/bin/env bash
# Set up (fast when already done), then run the test suite in the ROS environment of
# scripts/env.sh. Arguments go to pytest: `bash scripts/test.sh -k interfaces -x`.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
source scripts/env.sh
exec python -m pytest -q test "$@"
