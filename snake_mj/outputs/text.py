"""Numbers and Markdown tables as every written page shows them (the board's ``leaderboard.md``,
the results pages of :mod:`snake_mj.report`): one formatter, so that a number reads the same
wherever it is printed."""

from __future__ import annotations

import math
from typing import Any


def fmt(v: Any, digits: int = 3) -> str:
    """A number with ``digits`` significant digits, a list as ``(a, b)``, None as "–"."""
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (list, tuple)):
        return "(" + ", ".join(fmt(x, digits) for x in v) + ")"
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        if not (v == 0 or 1e-3 <= abs(v) < 1e5):
            return f"{v:.{max(digits - 1, 1)}e}"
        g = f"{v:.{digits}g}"
        return f"{v:.0f}" if "e" in g else g  # whole units, not g's "1.54e+03" from 10**digits up
    return str(v)


def cell(text: Any) -> str:
    """A table cell: pipes escaped, newlines folded."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def table(header: list[str], rows: list[list[Any]]) -> list[str]:
    """A Markdown table (cells already formatted; ``|`` escaped here)."""
    out = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows]
    return out + [""]


__all__ = ["cell", "fmt", "table"]
