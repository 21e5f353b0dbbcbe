"""numba's on-disk cache, made to see an edit in any module a kernel imports (private).

numba keys a cached kernel on its own source file alone ("cache invalidation fails to recognize
changes in symbols defined in a different file", numba's notes on caching). A kernel that calls a
kernel of another module, or reads its constants, is compiled with that module's code and keeps
it: after ``controllers/_tdc_kernel.py`` was edited, the blocks' C4/C5 law
(``snake_mj/blocks/_laws.py``, which calls its step) went on running the old step from the cache
(2026-12-24), so a run, a test or ``scripts/identity_check.py`` in a working tree measured code
that was no longer there.

The locators here stamp a kernel of this project's packages with the contents (SHA-256) of its
file and of every package module it imports, transitively, so that an edit to any of them
compiles it again. They keep numba's cache folders (``NUMBA_CACHE_DIR``, else ``__pycache__`` next
to the module, else the user's cache folder) and leave every other function to numba's own
locators. :func:`install` (called when :mod:`snake_mj` is imported) names them, then numba's, in
numba's configuration (``numba.core.config.CACHE_LOCATOR_CLASSES``, what
``NUMBA_CACHE_LOCATOR_CLASSES`` sets) as soon as numba is imported, without importing it; a user's
own ``NUMBA_CACHE_LOCATOR_CLASSES`` is left as it is. It is set in the process and not in its
environment, so that a program started from it that has no snake_mj still finds numba's own.
Importing this module does not import numba: the locators are made on first use.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.abc
import importlib.machinery
import os
import re
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
"""The folder that holds the packages (the checkout, or site-packages for an install)."""
PACKAGES = ("snake_mj", "controllers")


@functools.cache
def _module_file(module: str) -> Path | None:
    base = ROOT.joinpath(*module.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


_FROM = re.compile(r"^from[ \t]+([\w.]+)[ \t]+import[ \t]+(\([^)]*\)|[^\n]*)", re.M)
_IMPORT = re.compile(r"^import[ \t]+([^\n]*)", re.M)


def _names(text: str) -> list[str]:
    """The names of an import list (``a as b, c``, parenthesized over lines, comments dropped)."""
    text = re.sub(r"#[^\n]*", "", text).strip("() \t\n")
    return [part.split()[0] for part in text.replace("\n", " ").split(",") if part.strip()]


def _stat(path: Path) -> tuple[int, int]:
    st = path.stat()
    return st.st_mtime_ns, st.st_size


@functools.cache
def _imports_at(path: Path, mtime_ns: int, size: int) -> frozenset[Path]:
    text = path.read_text(encoding="utf-8")
    names = [n for m in _IMPORT.finditer(text) for n in _names(m.group(1))]
    for m in _FROM.finditer(text):
        names += [f"{m.group(1)}.{n}" if _module_file(f"{m.group(1)}.{n}") else m.group(1) for n in _names(m.group(2))]
    return frozenset(f for name in names if name.split(".")[0] in PACKAGES and (f := _module_file(name)))


def _imports(path: Path) -> frozenset[Path]:
    """The package modules that the module at ``path`` imports at its top level.

    That is where a module binds the globals its kernels read; a ``from M import name`` counts
    ``M.name`` when it is a module, else ``M``. A regular expression over the text (column-0
    ``import`` and ``from ... import`` statements, a parenthesized list over lines), not ``ast``:
    parsing the blocks' law module's 12 files took 48 ms, once per process that loads a kernel.
    Kept per (path, modification time, size), as numba keeps its own stamps."""
    return _imports_at(path, *_stat(path))


def dependencies(path: Path) -> tuple[Path, ...]:
    """``path`` and every package module it imports, transitively, sorted."""
    seen, todo = {path}, [path]
    while todo:
        for dep in _imports(todo.pop()) - seen:
            seen.add(dep)
            todo.append(dep)
    return tuple(sorted(seen))


@functools.cache
def _hash(files: tuple[tuple[Path, int, int], ...]) -> str:
    h = hashlib.sha256()
    for dep, _, _ in files:
        h.update(dep.relative_to(ROOT).as_posix().encode() + b"\0" + dep.read_bytes() + b"\0")
    return h.hexdigest()


def source_stamp(path: Path) -> str:
    """The SHA-256 of the contents of :func:`dependencies` (each file's path relative to
    :data:`ROOT`, then its bytes), in hex; hashed again when a file's modification time or size
    changes."""
    return _hash(tuple((dep, *_stat(dep)) for dep in dependencies(path)))


class _Dependencies:
    """The stamp of :func:`source_stamp` on a numba locator, for this project's modules only."""

    @classmethod
    def from_function(cls, py_func, py_file):
        path = Path(py_file).resolve()
        if not path.is_relative_to(ROOT) or path.relative_to(ROOT).parts[0] not in PACKAGES:
            return None
        return super().from_function(py_func, py_file)

    def get_source_stamp(self):
        try:
            return source_stamp(Path(self._py_file).resolve())
        except OSError:  # no source to read (a frozen application): numba's own stamp
            return super().get_source_stamp()


_BASES = {"UserProvidedDependencies": "UserProvidedCacheLocator", "InTreeDependencies": "InTreeCacheLocator",
          "UserWideDependencies": "UserWideCacheLocator"}
"""Each locator of this module and the numba locator whose cache folder it keeps."""
LOCATORS = ",".join([*(f"{__name__}.{name}" for name in _BASES), *_BASES.values(), "IPythonCacheLocator",
                     "ZipCacheLocator"])
"""This module's locators, then numba's own in numba's order."""


@functools.cache
def _locator(name: str) -> type:
    from numba.core import caching

    base = getattr(caching, _BASES[name])
    return type(name, (_Dependencies, base), {"__module__": __name__,
                                             "__doc__": f"numba's {base.__name__} with the dependencies' stamp."})


def __getattr__(name: str) -> Any:
    if name in _BASES:
        return _locator(name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _configure(config: Any) -> None:
    if not os.environ.get("NUMBA_CACHE_LOCATOR_CLASSES"):
        config.CACHE_LOCATOR_CLASSES = LOCATORS


class _ConfiguredLoader(importlib.abc.Loader):
    def __init__(self, loader: importlib.abc.Loader) -> None:
        self._loader = loader

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module) -> None:
        self._loader.exec_module(module)
        _configure(module)


class _ConfigFinder(importlib.abc.MetaPathFinder):
    """Finds ``numba.core.config`` as the path finder does, and configures it once executed."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname != "numba.core.config":
            return None
        spec = importlib.machinery.PathFinder.find_spec(fullname, path)
        if spec is not None and spec.loader is not None:
            spec.loader = _ConfiguredLoader(spec.loader)
        return spec


def install() -> None:
    """Name this module's locators in numba's configuration: now if numba is imported, else as
    soon as it is (once)."""
    config = sys.modules.get("numba.core.config")
    if config is not None:
        _configure(config)
    elif not any(isinstance(f, _ConfigFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _ConfigFinder())
