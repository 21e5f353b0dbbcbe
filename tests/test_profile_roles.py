"""scripts/profile_roles.py's reading of a py-spy raw profile (docs/performance.md's profiles): a
record whose process name holds newlines (``python -c`` code) is one record, and the test suite's
samples go to their role and to their test module or the command line of their process."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("profile_roles", ROOT / "scripts" / "profile_roles.py")
profile_roles = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(profile_roles)

WORKER = 'process 10:"python -m pytest";process 11:"/v/bin/python -u -c import sys;exec(eval(sys.stdin.readline()))"'
RAW = "\n".join([
    # a test's own sample: a figure drawn inside an import is a figure, owned by its test module
    f"{WORKER};test_x (tests/test_runner_cli.py:40);_find_and_load (<frozen>:1);"
    "write_figures (snake_mj/outputs/figures.py:200);savefig (matplotlib/figure.py:1) 7",
    # a process a test started, whose command line spans two lines (python -c code)
    f'{WORKER};process 12:"/work/x/.venv/bin/python -c import json',
    "n = 5",  # a line of the code that ends in a number is not the end of the record
    "from snake_mj import bench\";run_loop (snake_mj/runner.py:300);step (snake_mj/plant/mujoco.py:9) 5",
    "",  # blank lines between records
    # the wheel's fresh environment, under pytest's tmp_path; numba compiling
    f'{WORKER};process 13:"/tmp/pytest-of-root/pytest-145/popen-gw0/wheel0/venv/bin/python '
    '/tmp/pytest-of-root/pytest-145/popen-gw0/wheel0/venv/bin/snake-mj run gait";'
    "compile (numba/core/dispatcher.py:900) 3",
    "",
])
TRUNCATED = f"{WORKER};test_y (tests/test_bench.py:3);write_figures (snake_mj/outputs/figures.py:200)"
"""A last record without its count (a profile cut short)."""


def test_a_record_spanning_lines_is_one_and_every_sample_is_counted(tmp_path: Path) -> None:
    raw = tmp_path / "profile.txt"
    raw.write_text(RAW)
    recs = profile_roles.stacks(raw)
    assert [n for _, n in recs] == [7, 5, 3]
    assert "import json\\nn = 5\\nfrom snake_mj import bench" in recs[1][0]
    assert profile_roles.summarize(raw)["samples"] == 15.0


def test_a_truncated_last_record_is_reported_and_not_counted(tmp_path: Path, capsys) -> None:
    raw = tmp_path / "profile.txt"
    raw.write_text(RAW + TRUNCATED)
    assert [n for _, n in profile_roles.stacks(raw)] == [7, 5, 3]
    assert "an unfinished record" in capsys.readouterr().err


def test_the_suites_samples_go_to_their_role_and_owner(tmp_path: Path) -> None:
    raw = tmp_path / "profile.txt"
    raw.write_text(RAW)
    doc = profile_roles.summarize_tests(raw)
    assert doc["roles"] == {"run figures": 7, "control loop": 5, "numba compile": 3}
    assert doc["owners"] == {"test_runner_cli.py": 7,
                             "process: python -c import json\\nn = 5\\nfrom snake_mj import bench": 5,
                             "process: python snake-mj run gait": 3}
