"""scripts/suite_compiles.py (docs/performance.md, "The test suite's time"): the tests that compile
numba kernels, from numba's compile events in the pytest process, a kernel's callees counted in
its own time and not again."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("suite_compiles", ROOT / "scripts" / "suite_compiles.py")
suite_compiles = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(suite_compiles)

TESTS = '''
import numba


@numba.njit
def inner(x):
    return x + 1.0


@numba.njit
def outer(x):
    return inner(x) * 2.0


def test_compiles_two_kernels_one_inside_the_other():
    assert outer(1.0) == 4.0


def test_compiles_nothing():
    assert 1 + 1 == 2
'''


def test_a_test_that_compiles_is_listed_with_its_kernels_once(tmp_path: Path) -> None:
    (tmp_path / "test_sample.py").write_text(TESTS)
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "suite_compiles.py"), "--",
                        "-q", "-n", "0", "-p", "no:cacheprovider", "--rootdir", str(tmp_path), str(tmp_path)],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    lines = r.stdout.splitlines()
    head = next(ln for ln in lines if "compiles in the pytest workers" in ln)
    assert head.startswith("1 compiles"), head  # outer's compile; inner's runs inside it
    rows = [ln for ln in lines if ln.startswith("| ") and "test_sample.py" in ln]
    assert len(rows) == 1 and "test_compiles_two_kernels_one_inside_the_other" in rows[0], rows
    assert "outer " in rows[0] and "inner" not in rows[0]
