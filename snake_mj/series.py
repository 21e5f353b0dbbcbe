"""Long time series: the recorder's RAM budget and its spill to disk, chunked row reductions, and
the decimation of long series for figures and recordings.

A run's logged series are held in RAM while they fit :data:`RAM_BYTES`; a longer run keeps one
block of that size in RAM and writes each full block to one ``.npy`` file per signal
(:class:`SpillFiles`, in :func:`spill_dir`), so that its memory stays bounded whatever the
duration. The finished series of a spilled run are a :class:`SpilledSeries`: a mapping whose
every access maps the signal's file afresh (a read-only memory map), so that the pages a reader
touched leave the process with the array it drops; the files are deleted when the mapping is
freed. Before the first sample is stored the whole series' size is known (the first row's widths
times the planned sample count): a run whose series would fit neither in RAM nor on the spill
disk is refused with the number of bytes (:class:`SeriesTooLarge`, exit 2).

Code that reads a whole vector series works on row blocks of :data:`CHUNK_ROWS`
(:func:`row_norm`, :func:`save_npz`) and lets each block's pages go (:func:`drop_pages`); a series
of at most that many rows is processed in one block, exactly as before blocks existed. Figures and
recordings draw at most :data:`PLOT_MAX_SAMPLES` samples of a series (:func:`envelope_index`,
:func:`stride_index`).
"""

from __future__ import annotations

import math
import mmap
import os
import shutil
import tempfile
import weakref
import zipfile
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np

from snake_mj.errors import ScenarioError

RAM_BYTES = 256 * 2**20
"""Largest logged series (bytes) the recorder holds in RAM. Every catalog run of its default
length fits (300 s of C1 at the 10 ms log period, 70 floats a sample: 17 MB; 3000 s: 168 MB), so
those runs are recorded exactly as they always were; a longer run keeps one block of this size in
RAM and spills the rest, which keeps a process at a few hundred MB whatever the duration (four
parallel workers on an 8 GB machine). ``SNAKE_MJ_RECORDER_RAM_BYTES`` overrides it (tests make a
short run spill with it)."""
SPILL_DIR_ENV = "SNAKE_MJ_SPILL_DIR"
"""Environment variable naming the folder of spilled series (default: the system temporary folder)."""
CHUNK_ROWS = 2**20
"""Rows per block of a chunked reduction: a 10-link vector series block is 80 MB; series of up to
about 10⁴ s at the 10 ms log period are one block."""
PLOT_MAX_SAMPLES = 500_000
"""Most samples a figure line or a recorded plot holds (every run of up to 5000 s at the 10 ms log
period is drawn whole); a longer series is decimated (:func:`envelope_index`)."""


class SeriesTooLarge(ScenarioError):
    """The logged series of a run would not fit in RAM nor on the disk where they spill."""

    def __init__(self, samples: int, row_bytes: int, free_bytes: int, where: Path, context: str) -> None:
        need = samples * row_bytes
        super().__init__(
            "log_dt_s", f"the logged series would take {need} bytes ({format_bytes(need)}: {samples} samples of "
            f"{row_bytes} B), more than the {format_bytes(free_bytes)} free on {where} where long runs spill "
            f"({SPILL_DIR_ENV}); raise log_dt_s or shorten duration_s / --duration{context}")
        self.bytes = need
        self._args = (samples, row_bytes, free_bytes, where, context)


def format_bytes(n: float) -> str:
    """``n`` bytes in binary units (``7.28 TiB``)."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if abs(n) < 1024 or unit == "TiB":
            return f"{n:.3g} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    raise AssertionError("unreachable")


def ram_budget() -> int:
    """:data:`RAM_BYTES`, or ``SNAKE_MJ_RECORDER_RAM_BYTES`` when set (an integer >= 1)."""
    raw = os.environ.get("SNAKE_MJ_RECORDER_RAM_BYTES")
    if raw is None:
        return RAM_BYTES
    try:
        value = int(raw)
    except ValueError:
        value = 0
    if value < 1:
        raise ScenarioError("SNAKE_MJ_RECORDER_RAM_BYTES", f"bad value {raw!r}: must be an integer >= 1")
    return value


def spill_dir() -> Path:
    """The folder long runs spill into: ``$SNAKE_MJ_SPILL_DIR`` or the system temporary folder."""
    return Path(os.environ.get(SPILL_DIR_ENV) or tempfile.gettempdir())


class SpillFiles:
    """One ``.npy`` file per signal, sized for the whole run, written a block of rows at a time.

    Args:
        capacity: rows of every file.
        row_bytes: bytes of one row over every signal (for the disk check).
        context: what to quote in the refusal (the run's ``log_dt_s`` and ``duration_s``).

    Raises:
        SeriesTooLarge: the files would not fit on the spill disk.
    """

    def __init__(self, capacity: int, row_bytes: int, context: str = "") -> None:
        root = spill_dir()
        root.mkdir(parents=True, exist_ok=True)
        free = shutil.disk_usage(root).free
        if capacity * row_bytes > free:
            raise SeriesTooLarge(capacity, row_bytes, free, root, context)
        self.capacity = capacity
        self.folder = Path(tempfile.mkdtemp(prefix="snake_mj-series-", dir=root))
        self._cleanup = weakref.finalize(self, shutil.rmtree, self.folder, True)  # a run that raised
        self._files: dict[str, tuple[Path, int, int]] = {}  # name → (path, data offset, bytes per row)

    def add(self, name: str, shape: tuple[int, ...], rows_before: int) -> None:
        """A file for signal ``name`` (rows of ``shape``); its first ``rows_before`` rows are NaN
        (a signal first seen late), all others are written by :meth:`write`."""
        path = self.folder / f"{len(self._files)}.npy"
        mm = np.lib.format.open_memmap(path, mode="w+", dtype=np.float64, shape=(self.capacity, *shape))
        offset = mm.offset
        del mm  # a sparse file of the full size: disk blocks are used as rows are written
        row = 8 * math.prod(shape)
        self._files[name] = (path, offset, row)
        block = np.full((max(1, min(rows_before, CHUNK_ROWS)), *shape), np.nan)
        for start in range(0, rows_before, len(block)):
            self.write(name, start, block[: min(len(block), rows_before - start)])

    def write(self, name: str, start: int, rows: np.ndarray) -> None:
        """Write ``rows`` (C-contiguous float64) at row ``start`` of signal ``name``'s file."""
        path, offset, row = self._files[name]
        with open(path, "r+b") as f:
            f.seek(offset + start * row)
            f.write(memoryview(np.ascontiguousarray(rows, dtype=np.float64)).cast("B"))

    def series(self, count: int) -> SpilledSeries:
        """The first ``count`` rows of every signal (the files now belong to the result)."""
        out = SpilledSeries({name: path for name, (path, _, _) in self._files.items()}, count, self.folder)
        self._cleanup.detach()
        return out


class SpilledSeries(Mapping):
    """The time series of a spilled run, by signal name: each access is a read-only memory map of
    the first ``count`` rows of the signal's file, mapped afresh (the pages read leave the
    process with the array). The folder is deleted when this mapping is freed; a copy pickles as
    a plain dict of arrays (a process pool sends the data itself)."""

    def __init__(self, files: dict[str, Path], count: int, folder: Path) -> None:
        self._files, self._count = files, count
        self._cleanup = weakref.finalize(self, shutil.rmtree, folder, True)

    def __getitem__(self, name: str) -> np.ndarray:
        return np.load(self._files[name], mmap_mode="r")[: self._count]

    def __iter__(self) -> Iterator[str]:
        return iter(self._files)

    def __len__(self) -> int:
        return len(self._files)

    def __reduce__(self):
        return dict, ({k: np.array(v) for k, v in self.items()},)


def drop_pages(a: np.ndarray) -> None:
    """Let the resident pages of a memory-mapped array go (they stay in the page cache); a no-op
    for an array in RAM. Reading a whole spilled series otherwise keeps all of it in the process."""
    mm = getattr(a, "_mmap", None)  # numpy's memmap keeps its mmap here
    if isinstance(mm, mmap.mmap) and hasattr(mmap, "MADV_DONTNEED"):
        mm.madvise(mmap.MADV_DONTNEED)


def save_npz(path: Path, ts: Mapping) -> None:
    """``np.savez_compressed(path, **ts)``; a :class:`SpilledSeries` is written a block of rows at
    a time (the same arrays in the file, never all of a signal in memory)."""
    if not isinstance(ts, SpilledSeries):
        np.savez_compressed(path, **ts)
        return
    fmt = np.lib.format
    with zipfile.ZipFile(path, mode="w", compression=zipfile.ZIP_DEFLATED, allowZip64=True) as zf:
        for name in ts:
            a = ts[name]
            with zf.open(name + ".npy", "w", force_zip64=True) as f:
                fmt.write_array_header_1_0(f, fmt.header_data_from_array_1_0(a))
                for s in row_blocks(len(a)):
                    f.write(memoryview(np.ascontiguousarray(a[s])).cast("B"))
                    drop_pages(a)


def row_blocks(rows: int) -> Iterator[slice]:
    """Slices of at most :data:`CHUNK_ROWS` rows covering ``range(rows)`` (one when it is short)."""
    for start in range(0, max(rows, 1), CHUNK_ROWS):
        yield slice(start, min(start + CHUNK_ROWS, rows))


def row_norm(a: np.ndarray, nan_to_zero: bool = False) -> np.ndarray:
    """‖a[i]‖ of each row of a 2-D series, a block of rows at a time (``nan_to_zero``: NaN entries
    count as 0, as ``np.nan_to_num`` does)."""
    if len(a) <= CHUNK_ROWS:
        out = np.linalg.norm(np.nan_to_num(a) if nan_to_zero else a, axis=1)
        drop_pages(a)
        return out
    out = np.empty(len(a))
    for s in row_blocks(len(a)):
        block = np.asarray(a[s])
        out[s] = np.linalg.norm(np.nan_to_num(block) if nan_to_zero else block, axis=1)
        drop_pages(a)
    return out


def rows_finite(a: np.ndarray) -> np.ndarray:
    """Whether every entry of each row is finite, a block of rows at a time."""
    if len(a) <= CHUNK_ROWS:
        out = np.all(np.isfinite(a), axis=1)
        drop_pages(a)
        return out
    out = np.empty(len(a), bool)
    for s in row_blocks(len(a)):
        out[s] = np.all(np.isfinite(a[s]), axis=1)
        drop_pages(a)
    return out


def stride_index(samples: int, max_samples: int = PLOT_MAX_SAMPLES) -> np.ndarray | slice:
    """Every k-th sample, k the smallest stride that keeps at most ``max_samples`` (plus the last);
    ``slice(None)`` (all) when the series is short enough."""
    if samples <= max_samples:
        return slice(None)
    k = math.ceil(samples / max_samples)
    idx = np.arange(0, samples, k)
    return idx if idx[-1] == samples - 1 else np.append(idx, samples - 1)


def envelope_index(y: np.ndarray, max_samples: int = PLOT_MAX_SAMPLES) -> np.ndarray | slice:
    """Indices of a min/max envelope of a long scalar series: the series in ``max_samples / 2``
    buckets, each drawn by its smallest and its largest finite sample in time order (spikes and
    the oscillation's extent survive, unlike a plain stride), plus the first and last samples;
    ``slice(None)`` (all) when the series is short enough."""
    n = len(y)
    if n <= max_samples:
        return slice(None)
    buckets = max(1, max_samples // 2)
    size = math.ceil(n / buckets)
    pad = buckets * size - n
    ys = np.concatenate([np.asarray(y, float), np.full(pad, np.nan)]).reshape(buckets, size)
    finite = np.isfinite(ys)
    any_finite = finite.any(axis=1)
    lo = np.argmin(np.where(finite, ys, np.inf), axis=1)
    hi = np.argmax(np.where(finite, ys, -np.inf), axis=1)
    base = np.arange(buckets) * size
    idx = np.concatenate([[0, n - 1], (base + lo)[any_finite], (base + hi)[any_finite]])
    return np.unique(idx[idx < n])


__all__ = ["CHUNK_ROWS", "PLOT_MAX_SAMPLES", "RAM_BYTES", "SPILL_DIR_ENV", "SeriesTooLarge", "SpillFiles",
           "SpilledSeries", "drop_pages", "envelope_index", "format_bytes", "ram_budget", "row_blocks", "row_norm",
           "rows_finite", "save_npz", "spill_dir", "stride_index"]
