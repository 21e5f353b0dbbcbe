"""``snake-mj`` command line. Exit status: 0 success, 2 bad input, 3 diverged or failed run.

One module per family of commands, each command a parser (``add_*``) and a handler (``cmd_*``):
:mod:`snake_mj.cli.runs` (list, run, compare, render, figures), :mod:`snake_mj.cli.experiments`
(study, leaderboard, sweep, crosscheck, bench), :mod:`snake_mj.cli.tune` (tune), :mod:`snake_mj.cli.learn` (train) and
:mod:`snake_mj.cli.tools` (compile, report); what they share (exit codes, the input error, the
executor flags) is :mod:`snake_mj.cli.common`. A handler parses, calls the library and prints.
"""

from __future__ import annotations

import argparse
import sys
import warnings

import snake_mj
from snake_mj.cli import experiments, learn, runs, tools, tune
from snake_mj.cli.common import EXIT_INPUT, InputError, fail
from snake_mj.errors import ControlPeriodError, ParameterError, RenderUnavailable, ScenarioError

COMMANDS = (runs.add_list, runs.add_run, runs.add_compare, experiments.add_study, experiments.add_leaderboard,
            experiments.add_sweep, experiments.add_crosscheck, runs.add_render, experiments.add_bench,
            tools.add_compile, runs.add_figures, tune.add_parser, learn.add_parser, tools.add_report)
"""The subcommands' parsers, in the order ``snake-mj --help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="snake-mj", description="MuJoCo benchmark for planar snake-robot control "
                                 "(Mukherjee, Kar, Mukherjee 2021).")
    ap.add_argument("--version", action="version", version=f"snake-mj {snake_mj.__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    for add in COMMANDS:
        add(sub)
    return ap


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"snake-mj: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    warnings.showwarning = _show_warning
    ap = build_parser()
    args = ap.parse_args(argv)
    if args.command == "compare" and len(args.run_dirs) < 2:
        return fail("compare needs at least two run folders", EXIT_INPUT)
    from snake_mj.outputs.provenance import set_command

    set_command(sys.argv[1:] if argv is None else list(argv))  # the results' provenance names it
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            return int(args.func(args))
    except (ScenarioError, ParameterError, ControlPeriodError, InputError, RenderUnavailable) as e:
        return fail(str(e), EXIT_INPUT)
    except FileNotFoundError as e:
        return fail(f"{e.filename}: no such file or folder", EXIT_INPUT)
    except KeyboardInterrupt:
        return fail("interrupted", 130)
    finally:
        set_command(None)


if __name__ == "__main__":
    sys.exit(main())
