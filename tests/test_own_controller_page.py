"""The README's "Writing your own controller" file runs as printed, on both engines (issue 9)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from snake_mj.cli import main

README = Path(__file__).resolve().parent.parent / "README.md"


def _readme_controller() -> str:
    text = README.read_text()
    section = text[text.index("## Writing your own controller"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_readme_controller_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, engine: str) -> None:
    (tmp_path / "my_controller.py").write_text(_readme_controller())
    monkeypatch.chdir(tmp_path)
    out = tmp_path / engine
    rc = main(["run", "gait", "--engine", engine, "--duration", "1", "--quiet", "--out", str(out),
               "--set", 'controller.kind="my_controller.py:SerpenoidPD"'])
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "completed" and m["distance_m"] > 0.0
    assert (out / "figures" / "joint_error.png").exists()
