"""The recorder's RAM budget and its spill to disk, and the long-series helpers downstream."""

from __future__ import annotations

import gc
import json
import pickle
from pathlib import Path

import numpy as np
import pytest

from snake_mj import api, series
from snake_mj.cli import main
from snake_mj.recorder import Recorder
from snake_mj.scenarios import load
from snake_mj.series import SeriesTooLarge


def _rows(k: int, rng: np.random.Generator) -> list[dict]:
    rows = []
    for i in range(k):
        row = {"t": float(i), "theta": rng.normal(size=3), "p": rng.normal(size=2)}
        if i >= 7:  # a signal first seen late: NaN before
            row["late"] = float(i)
        if i % 5 == 3:  # a signal missing from some rows: NaN there
            del row["p"]
        rows.append(row)
    return rows


def _record(rows: list[dict], capacity: int, ram_bytes: int) -> Recorder:
    rec = Recorder(capacity, ram_bytes=ram_bytes)
    for r in rows:
        rec.add(r)
    return rec


def test_spilled_series_equal_the_ram_ones(tmp_path: Path, monkeypatch, rng) -> None:
    monkeypatch.setenv(series.SPILL_DIR_ENV, str(tmp_path))
    rows = _rows(40, rng)
    ram = _record(rows, 45, ram_bytes=10**9)
    spill = _record(rows, 45, ram_bytes=3 * 48)  # blocks of 3 rows of 6 floats
    assert not ram.spilled and spill.spilled
    a, b = ram.arrays(), spill.arrays()
    assert isinstance(b, series.SpilledSeries) and isinstance(b["t"], np.memmap)
    assert list(a) == list(b)
    for k in a:
        assert a[k].shape == b[k].shape and np.array_equal(a[k], b[k], equal_nan=True), k
    assert np.isnan(b["late"][:7]).all() and np.isnan(b["p"][3]).all()
    assert spill.arrays() is b
    copy = pickle.loads(pickle.dumps(b))  # through a process pool: the data itself
    assert type(copy) is dict and all(np.array_equal(copy[k], a[k], equal_nan=True) for k in a)
    kept = b["theta"]
    del b, spill
    gc.collect()
    assert list(tmp_path.iterdir()) == []  # the files go with the series
    assert np.array_equal(kept, a["theta"])  # an array still mapped stays readable


def test_a_series_larger_than_the_disk_is_refused_before_storing(monkeypatch, tmp_path: Path) -> None:
    monkeypatch.setenv(series.SPILL_DIR_ENV, str(tmp_path))
    rec = Recorder(10**15, ram_bytes=10**6, context=" (now log_dt_s = 0.001 s)")
    with pytest.raises(SeriesTooLarge) as e:
        rec.add({"t": 0.0, "theta": np.zeros(10)})
    assert e.value.key == "log_dt_s" and str(88 * 10**15) in str(e.value) and "--duration" in str(e.value)
    assert list(tmp_path.iterdir()) == []


def test_a_spilled_run_equals_the_unspilled_run_and_writes_the_same_files(tmp_path: Path, monkeypatch) -> None:
    sc = load("ch2-baseline", ["duration_s=1.5"])
    ref = api.write_run(api.simulate(sc, "analytic"), tmp_path / "ram", rrd=False)
    monkeypatch.setenv("SNAKE_MJ_RECORDER_RAM_BYTES", "20000")  # about 35 rows a block: the run spills 4 times
    monkeypatch.setenv(series.SPILL_DIR_ENV, str(tmp_path / "spill"))
    monkeypatch.setattr(series, "CHUNK_ROWS", 16)  # the row-block readers and the npz writer in blocks too
    res = api.simulate(sc, "analytic")
    assert isinstance(res.timeseries, series.SpilledSeries)
    out = api.write_run(res, tmp_path / "disk", rrd=False)
    for k, v in ref.result.timeseries.items():
        assert np.array_equal(v, res.timeseries[k], equal_nan=True), k
    volatile = {"wall_time_s", "real_time_factor", "controller_us_per_step"}
    assert {k: v for k, v in ref.metrics.items() if k not in volatile} == \
        {k: v for k, v in out.metrics.items() if k not in volatile}
    with np.load(tmp_path / "ram" / "timeseries.npz") as a, np.load(tmp_path / "disk" / "timeseries.npz") as b:
        assert a.files == b.files and all(np.array_equal(a[k], b[k], equal_nan=True) for k in a.files)
    for fig in (tmp_path / "ram" / "figures").iterdir():
        assert fig.read_bytes() == (tmp_path / "disk" / "figures" / fig.name).read_bytes(), fig.name
    assert json.loads((tmp_path / "disk" / "metrics.json").read_text())["status"] == "completed"


def test_the_cli_refuses_a_series_that_cannot_fit(capsys, tmp_path: Path) -> None:
    rc = main(["run", "gait", "--engine", "analytic", "--duration", "1e9", "--set", "log_dt_s=0.001", "--no-rrd",
               "--quiet", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1
    assert "log_dt_s" in err and "--duration" in err and "bytes" in err and "Traceback" not in err


def test_row_reductions_by_blocks_equal_the_whole_ones(monkeypatch, rng) -> None:
    a = rng.normal(size=(1000, 4))
    a[17, 2], a[400, 0] = np.nan, np.inf
    with np.errstate(over="ignore"):  # inf → the largest float, squared: inf, as with np.nan_to_num
        whole = (np.linalg.norm(a, axis=1), np.linalg.norm(np.nan_to_num(a), axis=1), np.all(np.isfinite(a), axis=1))
        monkeypatch.setattr(series, "CHUNK_ROWS", 64)
        blocks = (series.row_norm(a), series.row_norm(a, nan_to_zero=True), series.rows_finite(a))
    for w, b in zip(whole, blocks, strict=True):
        assert np.array_equal(w, b, equal_nan=True)


def test_the_channel_metrics_by_row_blocks_equal_the_whole_ones(monkeypatch) -> None:
    """The wall depth, the links inside and the first two links' wall-to-wall reversals (issue 27's
    C8/C9 transition claims) are computed a block of rows at a time; 37-row blocks change nothing."""
    from snake_mj.outputs import metrics

    res = api.simulate(load("ch6-channel", ["duration_s=6.0", "t_settle_s=1.0"]), "analytic")
    whole = metrics.compute(res)
    monkeypatch.setattr(series, "CHUNK_ROWS", 37)
    blocks = metrics.compute(res)
    keys = ("max_wall_penetration_m", "all_links_inside", "link1_reversals_per_pass", "link2_reversals_per_pass")
    assert whole["link1_reversals_per_pass"] is not None
    assert {k: whole[k] for k in keys} == {k: blocks[k] for k in keys}


def test_decimation_keeps_the_extremes_and_bounds_the_points(rng) -> None:
    y = np.sin(np.linspace(0, 2000 * np.pi, 100_001)) + 0.01 * rng.normal(size=100_001)
    y[31_337] = 50.0  # a spike a stride would miss
    y[500:600] = np.nan
    idx = series.envelope_index(y, max_samples=1000)
    assert len(idx) <= 1002 and np.all(np.diff(idx) > 0) and idx[0] == 0 and idx[-1] == len(y) - 1
    assert 31_337 in idx and np.nanmin(y[idx]) == np.nanmin(y) and np.nanmax(y[idx]) == 50.0
    assert series.envelope_index(y[:1000], max_samples=1000) == slice(None)
    s = series.stride_index(100_001, 1000)
    assert len(s) <= 1002 and s[-1] == 100_000 and series.stride_index(999, 1000) == slice(None)


def test_the_spill_folder_goes_with_a_run_that_raised(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv(series.SPILL_DIR_ENV, str(tmp_path))
    rec = Recorder(100, ram_bytes=64)
    rec.add({"t": 0.0, "x": np.zeros(3)})
    assert rec.spilled and len(list(tmp_path.iterdir())) == 1
    del rec
    gc.collect()
    assert list(tmp_path.iterdir()) == []
