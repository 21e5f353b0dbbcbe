"""The "Writing your own controller" page's file (docs/own-controller.md) runs as printed, on both
engines (issue 9)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from snake_mj.cli import main

PAGE = Path(__file__).resolve().parent.parent / "docs" / "own-controller.md"


def _page_controller() -> str:
    text = PAGE.read_text()
    section = text[text.index("# Writing your own controller"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_page_controller_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, engine: str) -> None:
    (tmp_path / "my_controller.py").write_text(_page_controller())
    monkeypatch.chdir(tmp_path)
    out = tmp_path / engine
    rc = main(["run", "gait", "--engine", engine, "--duration", "1", "--quiet", "--out", str(out),
               "--set", 'controller.kind="my_controller.py:SerpenoidPD"'])
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "completed" and m["distance_m"] > 0.0
    assert (out / "figures" / "joint_error.png").exists()
