#!/usr/bin/env bash
# One-shot set-up on a fresh Debian/Ubuntu machine: Mesa's EGL (off-screen rendering) and Chromium
# (the documentation's browser test, tests/test_docs_site.py) when they are missing, then a virtual
# environment in .venv with snake_mj and its test, ray, gym, tune, docs and rl extras (rl: PyTorch's CPU build
# and Stable-Baselines3, about 30 s), at the
# pinned versions of scripts/constraints.txt (the ones the tests passed with; a fresh machine gets
# the same numpy, scipy, mujoco and dm-control as CI). scripts/check_latest.sh tests the newest.
set -euo pipefail
cd "$(dirname "$0")/.."

if command -v apt-get >/dev/null 2>&1 && ! ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1'; then
  SUDO=""
  if [ "$(id -u)" != "0" ]; then SUDO="sudo"; fi
  echo "installing Mesa EGL (libegl1 libegl-mesa0 libgl1-mesa-dri) for off-screen rendering" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends \
    libegl1 libegl-mesa0 libgl1-mesa-dri libgles2 >/dev/null
fi
if command -v apt-get >/dev/null 2>&1 && ! command -v chromium >/dev/null 2>&1; then
  SUDO=""
  if [ "$(id -u)" != "0" ]; then SUDO="sudo"; fi
  echo "installing Debian's chromium for the documentation's browser test" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends chromium >/dev/null
fi

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install -q -c scripts/constraints.txt --upgrade pip
.venv/bin/python -m pip install -q -c scripts/constraints.txt -e '.[test,ray,gym,tune,docs,rl]'
# numba compiles each kernel on its first call; compile those of the whole catalogue now, one kernel
# family per process (snake_mj/parallel/precompile.py: about 21 s on 2 cores against 37 s in one process), so
# that the first run starts from a filled cache (about 1 s to the first control step)
.venv/bin/snake-mj compile --quiet
