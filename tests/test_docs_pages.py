"""The short README and the Python blocks of the docs' API page run as printed (issue 25).

The blocks' durations are shortened (``duration_s=...`` set to 0.3 s) and they run in a temporary
folder; everything else is the page's text.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MAIN_JOB = ("scripts/setup.sh && .venv/bin/snake-mj run ch6-channel --engine mujoco --duration 60 "
            "--out runs/ch6-channel-mujoco --video")
TESTS = "scripts/setup.sh && .venv/bin/python -m pytest"


def _blocks(text: str, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", text, re.S)


def test_readme_is_short_and_opens_with_the_two_commands() -> None:
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    shell = [line.strip() for b in _blocks(text, "bash") for line in b.splitlines() if line.strip()]
    assert shell[:2] == [MAIN_JOB, TESTS]
    assert TESTS.split("&& ")[1] in (ROOT / ".ci" / "run").read_text()  # CI runs the README's tests
    for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", text):  # every link into the repository resolves
        assert (ROOT / target).exists(), target


def _run_shortened(code: str, where: Path, monkeypatch: pytest.MonkeyPatch, name: str) -> None:
    monkeypatch.chdir(where)
    short = re.sub(r"duration_s=[0-9.]+", "duration_s=0.3", code)
    assert short != code, f"{name}: the block has no duration_s to shorten"
    exec(compile(short, name, "exec"), {})


def test_readme_python_block_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys) -> None:
    (code,) = _blocks((ROOT / "README.md").read_text(), "python")
    _run_shortened(code, tmp_path, monkeypatch, "README.md")
    status, folder, distance = capsys.readouterr().out.split()
    assert status == "completed" and (tmp_path / folder / "metrics.json").exists() and float(distance) >= 0.0


def test_api_page_examples_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys) -> None:
    """docs/api.md: a run on each engine with an override, compared; a board and a cross-check."""
    run_block, studies_block = _blocks((ROOT / "docs" / "api.md").read_text(), "python")
    _run_shortened(run_block, tmp_path, monkeypatch, "docs/api.md")
    out = capsys.readouterr().out
    assert out.startswith("completed runs/api-c1-analytic distance")
    assert "| analytic | completed |" in out and "| MuJoCo | completed |" in out
    import json

    m = json.loads((tmp_path / "runs" / "api-c1-analytic" / "metrics.json").read_text())
    assert "KP = 20.0" in m["scenario_file"] and m["duration_s"] == pytest.approx(0.3)
    assert not (tmp_path / "runs" / "api-c1-mujoco" / "run.rrd").exists()  # rrd=False
    _run_shortened(studies_block, tmp_path, monkeypatch, "docs/api.md")
    lines = capsys.readouterr().out.splitlines()
    # rank engine controller… success_rate iqm iqm_lo iqm_hi
    assert sorted(x.split(" ", 1)[1].rsplit(" ", 4)[0] for x in lines[:-1]) == ["analytic C1", "analytic C4 TDC"]
    name, gap = lines[-1].split()
    assert name == "gait-mu-0.1-0.6" and float(gap) >= 0.0
    assert (tmp_path / "runs" / "api-board" / "leaderboard.json").exists()
    assert (tmp_path / "runs" / "api-crosscheck" / "crosscheck.json").exists()


def test_import_snake_mj_is_light() -> None:
    """``import snake_mj`` loads neither numpy nor MuJoCo; ``snake_mj.run`` loads its module on
    first use, still without MuJoCo (the plant imports it when a MuJoCo run is built)."""
    import subprocess
    import sys

    code = ("import sys, snake_mj; assert 'numpy' not in sys.modules and 'mujoco' not in sys.modules; "
            "from snake_mj import Run, run; assert run.__module__ == 'snake_mj.api' and Run.__name__ == 'Run'; "
            "assert 'mujoco' not in sys.modules; print('ok')")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr
