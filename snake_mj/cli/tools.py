"""The ``snake-mj`` commands that maintain the installation and the documentation: ``compile``
(numba's cache) and ``report`` (the results pages)."""

from __future__ import annotations

import argparse
from pathlib import Path

from snake_mj.cli.common import EXIT_OK, InputError
from snake_mj.scenarios import ENGINES


def cmd_compile(args: argparse.Namespace) -> int:
    import time

    from snake_mj.experiments import crosscheck
    from snake_mj.parallel import precompile

    engines = ENGINES if args.engine == "both" else (args.engine,)
    # the whole catalogue's warm-up takes in the studies' own configurations (the cross-check's)
    extra = () if args.scenarios else crosscheck.warm_jobs()
    t0 = time.perf_counter()
    try:
        rows = precompile.warm(args.scenarios or None, engines, args.workers, quiet=args.quiet, extra=extra)
    except ValueError as e:  # the settings, checked in one place (precompile.warm)
        raise InputError(str(e)) from None
    failed = [r for r in rows if r["status"] != "ok"]
    if not args.quiet:
        for r in rows:
            what = r.get("error") or (", ".join(r["compiled"]) if r["compiled"] else "nothing new")
            print(f"{r['scenario']:<24} {r['engine']:<8} {r['part']:<5} {r['seconds']:6.2f} s  {r['status']}: {what}")
    print(f"snake-mj compile: {len(rows)} warm-up runs in {time.perf_counter() - t0:.1f} s, {len(failed)} failed")
    return 1 if failed else EXIT_OK


def add_compile(sub) -> None:
    p = sub.add_parser("compile", help="compile the numba kernels of scenarios into the on-disk cache, in "
                       "parallel processes (scripts/setup.sh runs it once for the whole catalogue)")
    p.add_argument("scenarios", nargs="*", help="catalog names or TOML paths (default: the whole catalogue)")
    p.add_argument("--engine", choices=("mujoco", "analytic", "both"), default="both")
    p.add_argument("--workers", type=int, help="processes (default: the CPU count)")
    p.add_argument("--quiet", action="store_true", help="only the summary line (no progress bar)")
    p.set_defaults(func=cmd_compile)


def cmd_report(args: argparse.Namespace) -> int:
    from snake_mj import report

    limit = report.MAX_RRD_MB if args.max_rrd_mb is None else args.max_rrd_mb
    if not limit >= 0:
        raise InputError(f"--max-rrd-mb {args.max_rrd_mb}: must be >= 0")
    if args.rebuild:
        if args.dirs or args.main or args.note or args.summary:
            raise InputError("--rebuild takes the pages' folder only (the data beside its pages): no DIR, --main, "
                             "--note or --summary")
        pages = report.rebuild(Path(args.rebuild))
        print(f"{len(pages)} pages and index.md rewritten in {args.rebuild} from their data")
        return EXIT_OK
    if not args.dirs:
        raise InputError("report needs result folders (DIR ...), or --rebuild PAGES_DIR")
    pages = report.build([Path(d) for d in args.dirs], Path(args.out), Path(args.main) if args.main else None,
                         args.note or "", limit, args.summary or "")
    for p in pages:
        print(f"{p['file']:<40} {p['title']}  (commit {p['commit']})")
    print(f"{len(pages)} pages and index.md in {args.out}")
    return EXIT_OK


def add_report(sub) -> None:
    p = sub.add_parser("report", help="the site's results pages from result folders (claims.json, leaderboard.json, "
                       "crosscheck.json, bench.json, tune.json, sweep.json, run folders)")
    p.add_argument("dirs", nargs="*", metavar="DIR", help="result folders, or folders holding them (searched)")
    p.add_argument("--rebuild", metavar="PAGES_DIR", help="write the pages of a results folder again from the data "
                   "beside them (no runs): what docs/results' committed data gives")
    p.add_argument("--out", default="docs/results", help="the pages' folder, emptied first (default docs/results)")
    p.add_argument("--main", metavar="RUN_DIR", help="the main job's run folder (default: the first run with a video)")
    p.add_argument("--note", help="a sentence shown at the top of every page (e.g. that the runs were shortened)")
    p.add_argument("--summary", help="a sentence for the index page only (scripts/make_results.sh: its wall time)")
    p.add_argument("--max-rrd-mb", type=float, help="copy a run's run.rrd up to this size in MB (default 50)")
    p.set_defaults(func=cmd_report)


__all__ = ["add_compile", "add_report"]
