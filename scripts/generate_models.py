#!/usr/bin/env python3
"""Regenerate the MJCF files shipped in ``models/`` from the builders (the snakes at n = 10 from
:mod:`snake_mj.robots.snake.mjcf`, the side examples from :mod:`snake_mj.robots`).

Usage: ``python scripts/generate_models.py [--check]``. With ``--check`` nothing is written and
the exit status is 1 if a file differs from the builder's output.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import snake_mj  # noqa: F401  (sets MUJOCO_GL before dm_control is imported)
from snake_mj.mjcf import to_xml
from snake_mj.robots.double_pendulum.mujoco import build_double_pendulum
from snake_mj.robots.snake.mjcf import build_channel, build_planar
from snake_mj.robots.wmr.mujoco import build_wmr

MODELS = Path(__file__).resolve().parent.parent / "models"


def model_texts() -> dict[str, str]:
    """File name → MJCF text for every shipped model."""
    return {
        "planar_snake.xml": to_xml(build_planar()),
        "channel_snake.xml": to_xml(build_channel()),
        "double_pendulum.xml": to_xml(build_double_pendulum()),
        "wmr.xml": to_xml(build_wmr()),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only compare, do not write")
    args = ap.parse_args(argv)
    bad = 0
    MODELS.mkdir(exist_ok=True)
    for name, text in model_texts().items():
        path = MODELS / name
        if args.check:
            if not path.exists() or path.read_text() != text:
                print(f"{path} differs from the builder's output", file=sys.stderr)
                bad = 1
        else:
            path.write_text(text)
            print(f"wrote {path}")
    return bad


if __name__ == "__main__":
    sys.exit(main())
