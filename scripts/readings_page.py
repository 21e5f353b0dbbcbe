"""Write docs/readings.md, the site's figure-readings page, from snake_mj/scenarios/studies/readings.toml.

Usage::

    python scripts/readings_page.py            # writes docs/readings.md
    python scripts/readings_page.py --check    # exits 1 if the page differs from what the data gives

``tests/test_readings.py`` runs the check.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "readings.md"


def page_text() -> str:
    from snake_mj.experiments import readings
    from snake_mj.experiments.study import load_study, study_names

    cited: dict[str, list[str]] = {}
    for name in study_names():
        for c in load_study(name).claims:
            if c.reading and f"{c.id}" not in cited.get(c.reading, []):
                cited.setdefault(c.reading, []).append(c.id)
    return readings.markdown(readings.load(), cited)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    args = ap.parse_args(argv)
    text = page_text()
    if args.check:
        same = PAGE.is_file() and PAGE.read_text() == text
        print("docs/readings.md is up to date" if same else "docs/readings.md differs: run scripts/readings_page.py")
        return 0 if same else 1
    PAGE.write_text(text)
    print(f"wrote {PAGE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
