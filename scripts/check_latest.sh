#!/usr/bin/env bash
# Newer-versions check (not the README's set-up): a separate virtual environment, .venv-latest,
# with the newest releases that pyproject.toml's bounds admit (no constraints file), then the test
# suite. A failure here means scripts/constraints.txt must not be moved forward yet.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
rm -rf .venv-latest
"$PY" -m venv .venv-latest
.venv-latest/bin/python -m pip install -q --upgrade pip
.venv-latest/bin/python -m pip install -q --upgrade -e '.[test,ray,gym,tune,docs]'
.venv-latest/bin/python -m pip list --format=freeze | grep -iE \
  '^(numpy|scipy|mujoco|dm.control|numba|rerun-sdk|ray|gymnasium|optuna)=' >&2
exec .venv-latest/bin/python -m pytest "$@"
