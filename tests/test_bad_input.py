"""Bad input never crashes, property-based (Hypothesis), through ``snake_mj.cli.main`` in-process.

The rule: a value outside a key's documented range (NaN; ±inf except where inf means "no limit";
the wrong type; an out-of-enum string; a number outside the ranges of
:mod:`snake_mj.scenarios.validation`, of the parameter dataclasses and of the controllers'
``Params``), an unknown key, bad TOML or a bad command-line flag exits 2 with a one-line message
naming the key or flag. A value inside the ranges runs (0.1 s): exit 0, or exit 3 with its reason
when the combination legitimately diverges or the controller fails (huge but finite gains, masses,
noise); never a traceback, never another exit code, never a hang. Any value at all falls in one of
those cases. The neighbourhood of the defaults (each numeric key scaled by 0.5-1) is valid.

Hypothesis runs derandomized (the same examples every run, no example database) with small
example counts: 346 generated cases, 16 of them short runs, about 80 s of CPU in all.
"""

from __future__ import annotations

import contextlib
import io
import math
import pickle
import signal
import tempfile
import warnings
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from snake_mj.checks import ITERATIONS_MAX, N_LINKS_MAX
from snake_mj.cli import main
from snake_mj.errors import ParameterError, ScenarioError
from snake_mj.scenarios import load
from snake_mj.scenarios.validation import _INF_OK, _RANGES

SCENARIOS = ("gait", "ch2-baseline", "ch2-smc", "ch2-asmc", "ch3-tdc", "ch4-artdc", "ch5-flat", "ch5-flat-arc",
             "ch6-channel", "ch6-channel-arc", "ex-double-pendulum", "ex-wmr-circle")
"""One catalog scenario per controller (every robot kind among them)."""
_SKIP = {"name", "description", "book", "robot.kind", "controller.kind", "duration_s"}
"""Labels, the kinds (they switch the whole tree) and the run's length (set by the test)."""
SETTINGS = dict(deadline=None, derandomize=True, database=None, suppress_health_check=list(HealthCheck))
HANG_S = 120


def _leaves(tree: dict[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    out = []
    for k, v in tree.items():
        if isinstance(v, dict):
            out += _leaves(v, f"{prefix}{k}.")
        elif f"{prefix}{k}" not in _SKIP:
            out.append((f"{prefix}{k}", v))
    return out


KEYS = [(name, key, default) for name in SCENARIOS for key, default in _leaves(load(name).data)]
NUMERIC = [(n, k, d) for n, k, d in KEYS if isinstance(d, (int, float)) and not isinstance(d, bool)]
STRINGS = [(n, k, d) for n, k, d in KEYS if isinstance(d, str)]
LISTS = [(n, k, d) for n, k, d in KEYS if isinstance(d, list)]
POSITIVE_GAINS = {
    "gait": ("kp_t", "kp", "kd"), "ch2-baseline": ("KP", "KD", "kn", "k1", "k2", "Kz", "Klam", "eps"),
    "ch2-smc": ("KP", "KD", "Kn", "Kv"), "ch2-asmc": ("KP", "KD", "Kn", "Kv", "mu"),
    "ch3-tdc": ("KP", "KD", "Kn", "Kv", "K", "Mbar"), "ch5-flat": ("Ka1", "Ka2", "Kn1", "Kn2", "Kn_plus_1", "Kv"),
    "ch6-channel": ("KP", "KD", "kN", "k1", "k2", "kz", "klam", "eps"), "ex-double-pendulum": ("kp", "kd"),
    "ex-wmr-circle": ("eps",)}
"""Controller gains the book's error dynamics need positive (a Hurwitz polynomial, a positive
definite matrix, a positive boundary layer)."""
NONNEGATIVE = {"gait": ("kd_t", "nominal_ct", "nominal_cn", "ramp_s"), "ch2-smc": ("eta", "boundary_layer"),
               "ch2-asmc": ("eta0", "eta_bar"), "ch5-flat": ("nominal_ct", "nominal_cn")}


def _toml(v: Any) -> str:
    """A value as the TOML text of a ``--set``."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml(x)}" for k, x in v.items()) + "}"
    return str(v)


class _Hang(Exception):
    pass


def _alarm(*_: Any) -> None:
    raise _Hang()


def cli(argv: list[str]) -> tuple[int, str]:
    """(exit status, stderr) of ``snake-mj argv`` in this process; a traceback fails the test."""
    err = io.StringIO()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(HANG_S)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
            rc = main(argv)
    except SystemExit as e:  # argparse: exit 2 with its usage line
        rc = int(e.code or 0)
    except _Hang:
        pytest.fail(f"snake-mj {' '.join(argv)}: no answer in {HANG_S} s")
    except BaseException as e:
        pytest.fail(f"snake-mj {' '.join(argv)}: traceback {type(e).__name__}: {e}")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    return rc, err.getvalue()


def run_set(scenario: str, key: str, value: str, engine: str = "analytic") -> tuple[int, str]:
    with tempfile.TemporaryDirectory(prefix="snake_mj-bad-input-") as tmp:
        return cli(["run", scenario, "--engine", engine, "--duration", "0.1", "--no-rrd", "--quiet", "--out",
                    f"{tmp}/r", "--set", f"{key}={value}"])


def assert_refused(rc: int, err: str, name: str, what: str) -> None:
    """Exit 2, one line (after any warnings) starting ``snake-mj:`` that names ``name``."""
    lines = [x for x in err.strip().splitlines() if not x.startswith("snake-mj: warning:")]
    assert rc == 2, f"{what}: exit {rc}, expected 2; stderr: {err.strip()[-300:]}"
    assert "Traceback" not in err, what
    assert lines and name in lines[-1], f"{what}: the message does not name {name!r}: {lines[-1:]}"
    if not lines[-1].startswith("usage:") and "error: argument" not in lines[-1]:  # argparse's own two lines
        assert len(lines) == 1 and lines[0].startswith("snake-mj: "), f"{what}: {lines}"


def assert_ran(rc: int, err: str, what: str) -> None:
    """Exit 0, or exit 3 with the reason (diverged or failed)."""
    assert rc in (0, 3), f"{what}: exit {rc}; stderr: {err.strip()[-300:]}"
    if rc == 3:
        assert "diverged: " in err or "failed: " in err, f"{what}: exit 3 without a reason: {err[-300:]}"


def _out_of_range(key: str) -> st.SearchStrategy:
    r = _RANGES[key]
    below = st.floats(r.lo - 1e6, r.lo, exclude_max=not r.lo_open) if math.isfinite(r.lo) else st.nothing()
    above = st.floats(r.hi, r.hi + 1e6, exclude_min=not r.hi_open) if math.isfinite(r.hi) else st.nothing()
    return st.one_of(below, above)


INT_RANGES = {"robot.n": (2, N_LINKS_MAX), "seed": (0, 2**63 - 1), "mujoco.iterations": (0, ITERATIONS_MAX),
              "perturb.delay_steps": (0, 2**63 - 1)}


@st.composite
def invalid_numeric(draw) -> tuple[str, str, str, str]:
    """(scenario, key, TOML value, what) of a numeric key given a value it must refuse."""
    scenario, key, default = draw(st.sampled_from(NUMERIC))
    leaf = key.split(".")[-1]
    bad: list[st.SearchStrategy] = [st.just(math.nan), st.just("zz"), st.just(True), st.just({"x": 1.0})]
    if key not in _INF_OK:
        bad.append(st.sampled_from([math.inf, -math.inf]))
    if isinstance(default, int):
        bad.append(st.floats(-1e3, 1e3).filter(lambda x: x != int(x)))
        if key in INT_RANGES:
            lo, hi = INT_RANGES[key]
            bad.append(st.integers(lo - 10**6, lo - 1) | st.integers(hi + 1, hi + 10**6) if hi < 2**62
                       else st.integers(-10**6, lo - 1))
    if key in _RANGES:
        bad.append(_out_of_range(key))
    if key.startswith("controller.") and leaf in POSITIVE_GAINS.get(scenario, ()):
        bad.append(st.floats(-1e6, 0.0))
    if key.startswith("controller.") and leaf in NONNEGATIVE.get(scenario, ()):
        bad.append(st.floats(-1e6, 0.0, exclude_max=True))
    if key.startswith("perturb.") and leaf != "delay_steps":
        bad.append(st.floats(-1e6, 0.0, exclude_max=True) if not leaf.endswith("_scale")
                   else st.floats(1e-300, 1e-4) | st.floats(1e4, 1e300))
    value = draw(st.one_of(*bad))
    return scenario, key, _toml(value), f"{scenario} --set {key}={_toml(value)}"


@st.composite
def invalid_other(draw) -> tuple[str, str, str, str]:
    """An enumeration given a word outside it, a list of the wrong length or element type, or a
    number where a table is, or an unknown key."""
    kind = draw(st.sampled_from(["enum", "list", "unknown"]))
    word = "zz" + draw(st.text("abcdefghij_", min_size=1, max_size=8))  # no enumeration has a zz… member
    if kind == "enum":
        scenario, key, _ = draw(st.sampled_from(STRINGS))
        return scenario, key, _toml(word), f"{scenario} --set {key}={word}"
    if kind == "list":
        scenario, key, default = draw(st.sampled_from(LISTS))
        n = len(default)
        value = draw(st.sampled_from([[1.0] * (n + 1), ["a"] * n, [math.nan] * n, [1e5] * n if key == "initial.p_m"
                                      else [[1.0]] * n, 3.0]))
        return scenario, key, _toml(value), f"{scenario} --set {key}={_toml(value)}"
    scenario = draw(st.sampled_from(SCENARIOS))
    table = draw(st.sampled_from(["", "robot.", "controller.", "friction.", "initial.", "reference."]))
    key = table + word
    return scenario, key, "1.0", f"{scenario} --set {key}=1.0"


def _named(scenario: str, key: str) -> str:
    """What the refusal of ``key`` names: its leaf, or the table the robot kind does not have."""
    head = key.split(".")[0]
    return head if "." in key and head not in load(scenario).data else key.split(".")[-1]


@settings(max_examples=160, **SETTINGS)
@given(invalid_numeric())
def test_an_invalid_number_exits_2_naming_the_key(case) -> None:
    scenario, key, value, what = case
    rc, err = run_set(scenario, key, value)
    assert_refused(rc, err, key.split(".")[-1], what)


@settings(max_examples=80, **SETTINGS)
@given(invalid_other())
def test_an_invalid_word_list_or_key_exits_2_naming_the_key(case) -> None:
    scenario, key, value, what = case
    rc, err = run_set(scenario, key, value)
    assert_refused(rc, err, _named(scenario, key), what)


@settings(max_examples=8, **SETTINGS)
@given(st.sampled_from(NUMERIC), st.floats(allow_nan=True, allow_infinity=True) | st.integers(-10**9, 10**9),
       st.sampled_from(["analytic", "mujoco"]))
def test_any_number_is_refused_or_runs(case, value, engine) -> None:
    """Huge, tiny, negative, integral: exit 2 naming the key, or 0, or 3 with a reason."""
    scenario, key, _ = case
    rc, err = run_set(scenario, key, _toml(value), engine)
    what = f"{scenario} on {engine} --set {key}={_toml(value)}"
    if rc == 2:
        assert_refused(rc, err, key.split(".")[-1], what)
    else:
        assert_ran(rc, err, what)


COUPLED = {"controller.Gamma11", "controller.Gamma12", "controller.Gamma22", "control_dt_s", "physics_dt_s",
           "log_dt_s"}
"""Keys checked together, so that one scaled alone may leave the valid set: C5's Γ blocks (Γ > 0
with Λ > 0, eq. 4.9) and the periods (whole multiples of each other)."""
CHANNEL_COUPLED = {"channel.width_m", "initial.heading_rad"}
"""In the channel the straight initial body must lie between the walls (its width and heading)."""


@settings(max_examples=8, **SETTINGS)
@given(st.sampled_from([c for c in NUMERIC if c[1] not in COUPLED
                         and not (load(c[0]).robot_kind == "channel" and c[1] in CHANNEL_COUPLED)]),
       st.floats(0.5, 1.0),
       st.sampled_from(["analytic", "mujoco"]))
def test_the_neighbourhood_of_the_defaults_runs(case, scale, engine) -> None:
    scenario, key, default = case
    value = max(round(default * scale), 2 if key == "robot.n" else 0) if isinstance(default, int) else default * scale
    rc, err = run_set(scenario, key, _toml(value), engine)
    assert_ran(rc, err, f"{scenario} on {engine} --set {key}={_toml(value)}")


FLOAT_FLAGS = [(["run", "gait", "--engine", "analytic"], "--duration"),
               (["study", "ch2", "--engine", "analytic"], "--duration"),
               (["leaderboard", "--engine", "analytic"], "--duration"),
               (["sweep", "gait", "--engine", "analytic"], "--duration"),
               (["crosscheck", "gait"], "--duration"), (["render", "gait"], "--duration"),
               (["render", "gait"], "--fps"), (["render", "gait"], "--speed")]
INT_FLAGS = [(["run", "gait", "--engine", "analytic", "--duration", "0.1"], "--seed"),
             (["study", "ch2", "--engine", "analytic"], "--jobs"),
             (["leaderboard", "--engine", "analytic"], "--seeds"),
             (["leaderboard", "--engine", "analytic"], "--workers"),
             (["sweep", "gait", "--engine", "analytic"], "--seeds"),
             (["sweep", "gait", "--engine", "analytic"], "--workers"),
             (["sweep", "gait", "--engine", "analytic", "--random", "friction.ct=0:1"], "--samples"),
             (["crosscheck", "gait"], "--workers"), (["compile", "gait"], "--workers")]


@settings(max_examples=60, **SETTINGS)
@given(st.data())
def test_an_invalid_flag_exits_2_naming_it(data) -> None:
    """Every numeric flag of run, study, leaderboard, sweep, crosscheck, render and compile (bench
    has none): zero, negative, NaN, inf, huge, not a number."""
    if data.draw(st.booleans()):
        argv, flag = data.draw(st.sampled_from(FLOAT_FLAGS))
        bad = st.floats(-1e300, 0.0) | st.sampled_from(["nan", "inf", "-inf", "x"])
        if flag == "--fps":
            bad = bad | st.floats(241.0, 1e300)
        value = data.draw(bad)
    else:
        argv, flag = data.draw(st.sampled_from(INT_FLAGS))
        value = data.draw(st.integers(-10**6, 0) | st.sampled_from(["1.5", "x", "nan"]))
        if flag == "--seed":
            value = data.draw(st.integers(-10**12, -1) | st.integers(2**63, 2**70) | st.sampled_from(["x", "1.5"]))
    with tempfile.TemporaryDirectory(prefix="snake_mj-bad-flag-") as tmp:
        extra = [] if argv[0] == "compile" else ["--out", f"{tmp}/o"]
        rc, err = cli([*argv, flag, str(value), *extra])
    assert_refused(rc, err, flag.lstrip("-"), f"{' '.join(argv)} {flag} {value}")


@settings(max_examples=30, **SETTINGS)
@given(st.text(min_size=1, max_size=40))
def test_a_bad_scenario_file_or_override_exits_2(text) -> None:
    """A scenario file that is not TOML (or not a scenario), an override without '=' or with a
    value that is neither TOML nor a bare word."""
    with tempfile.TemporaryDirectory(prefix="snake_mj-bad-toml-") as tmp:
        path = Path(tmp) / "s.toml"
        path.write_text(text + "\n= [")  # never valid TOML
        rc, err = cli(["run", str(path), "--engine", "analytic", "--duration", "0.1", "--out", f"{tmp}/r"])
        assert_refused(rc, err, "s.toml", f"scenario file {text!r}")
        rc, err = cli(["run", "gait", "--engine", "analytic", "--duration", "0.1", "--out", f"{tmp}/r", "--set",
                       "friction.ct=[" + text])
        assert_refused(rc, err, "friction.ct", f"--set friction.ct=[{text!r}")
    rc, err = cli(["run", "gait", "--set", "friction.ct"])
    assert_refused(rc, err, "friction.ct", "--set without =")


def test_valid_seeds_and_the_listed_crashes() -> None:
    """The cases of issue 22: each exits 2 naming its key (both engines), a valid seed runs."""
    for engine in ("analytic", "mujoco"):
        for key, value in (("friction.kappa", "-1"), ("robot.n", "100000"), ("seed", "-1")):
            rc, err = run_set("gait", key, value, engine)
            assert_refused(rc, err, key, f"{key}={value} on {engine}")
    rc, err = cli(["run", "gait", "--engine", "analytic", "--duration", "0.1", "--seed", "-1"])
    assert_refused(rc, err, "seed", "--seed -1")
    rc, err = run_set("ch2-baseline", "seed", str(2**63 - 1))
    assert_ran(rc, err, "the largest seed")


@pytest.mark.parametrize("exc", [ScenarioError("robot.n", "bad"), ParameterError("robot.mass", -1.0, "bad")])
def test_errors_cross_a_process_pool(exc) -> None:
    """A worker's bad-input error reaches the parent as itself (exit 2 there, not a pickling error)."""
    back = pickle.loads(pickle.dumps(exc))
    assert type(back) is type(exc) and str(back) == str(exc)


@pytest.mark.parametrize("kind", ["folder", "binary", "empty name"])
def test_a_scenario_path_that_cannot_be_read_exits_2(kind, tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    if kind == "folder":
        path.mkdir()
    elif kind == "binary":
        path.write_bytes(b"\xff\xfe\x00 = 1")
    else:
        path = tmp_path / ".toml"
        path.write_text("= 1")
    rc, err = cli(["run", str(path), "--engine", "analytic", "--duration", "0.1", "--out", str(tmp_path / "r")])
    assert_refused(rc, err, path.name, kind)


@pytest.mark.parametrize("metrics,npz", [("{}", None), ("not json", None), ('{"scenario_file": "= ["}', None),
                                         ('{"scenario_file": ""}', b"not a zip")])
def test_an_unreadable_run_folder_exits_2(metrics, npz, tmp_path: Path) -> None:
    import numpy as np

    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        (tmp_path / d / "metrics.json").write_text(metrics)
        if npz is None:
            np.savez(tmp_path / d / "timeseries.npz", t=np.zeros(3))
        else:
            (tmp_path / d / "timeseries.npz").write_bytes(npz)
    rc, err = cli(["compare", str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(tmp_path / "c")])
    assert_refused(rc, err, "not a readable run folder", metrics)
