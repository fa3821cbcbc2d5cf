#!/usr/bin/env bash
# Set up .venv if needed, then build the HTML book into out/book/ (open out/book/index.html).
# The notebooks run in fast mode (cached in out/book-cache/ until they or the package change);
# the reproduction report's Blocks World benchmark runs on the full paper set unless AICON_FAST=1.
# Arguments go to docs/build.py (--out DIR, --executed DIR, --jobs N).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL=${MUJOCO_GL:-egl}
exec .venv/bin/python docs/build.py "$@"
