"""The scenario catalog: one TOML file per book scenario, strict keys, ``--set`` overrides.

A scenario is data. :func:`load` reads a catalog name or a path, merges it over the defaults
of its robot kind and controller kind, applies dotted ``--set`` overrides (values parsed as TOML;
an override of ``controller.kind`` to another controller replaces the file's ``[controller]``
table by that controller's defaults and the ``controller.*`` overrides) and validates every key
and type; the result (:class:`Scenario`) is fully resolved, so it can
be written back (:meth:`Scenario.to_toml`) and repeated exactly. Unknown keys are errors.
"""

from __future__ import annotations

import copy
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from snake_mj.checks import ITERATIONS_MAX, MUJOCO_SOLVERS, N_LINKS_MAX, PHYSICS_STEPS_MAX, POSITION_MAX_M, SEED_MAX
from snake_mj.errors import ScenarioError
from snake_mj.robots.spec import robot_spec, robots
from snake_mj.scenario import Scenario
from snake_mj.scenarios.validation import ENGINES, SUBSTEPS_MAX, validate

if TYPE_CHECKING:
    from controllers import Controller

COMMON: dict[str, Any] = {
    "name": "",
    "description": "",
    "book": "",
    "duration_s": 300.0,
    "control_dt_s": 0.001,
    "physics_dt_s": 0.001,
    "t_settle_s": 20.0,
    "log_dt_s": 0.01,
    "seed": 0,
    "kernels": "numba",  # model kernels of the analytic plant and the controllers: "numba" or "numpy"
    "engines": ["analytic", "mujoco"],
    "reference": {"heading_rad": -math.pi / 4, "speed_mps": 0.05},
    "gait": {"alpha_rad": math.radians(30.0), "delta_rad": math.radians(72.0)},
    "initial": {"heading_rad": 0.0, "p_m": [0.0, 0.0]},
    "friction": {"schedule": "ch2", "ct": 0.5, "cn": 3.0, "resample_s": 1.0, "kappa": 0.2, "wall": "book"},
    "analytic": {"friction_law": "viscous", "substeps": "auto", "eps_v": 1e-4, "contact_s": 0.0},
    "mujoco": {"solver": "", "iterations": 0},  # "" / 0: the model's own (CG planar, Newton channel; 100)
    "perturb": {  # off by default; units and meaning: snake_mj/perturb.py
        "noise_theta_rad": 0.0, "noise_theta_dot_radps": 0.0, "noise_p_m": 0.0, "noise_p_dot_mps": 0.0,
        "delay_steps": 0, "torque_limit_nm": 0.0, "nominal_mass_scale": 1.0, "nominal_inertia_scale": 1.0,
        "nominal_length_scale": 1.0, "nominal_friction_scale": 1.0, "initial_heading_sd_rad": 0.0,
        "initial_posture_sd_rad": 0.0,
    },
    "controller": {"kind": "gait"},
}
"""The tree every robot kind's defaults start from: each kind's spec drops the tables it does not
have (``RobotSpec.drops``) and sets its own keys (``RobotSpec.defaults``, its ``robot`` table
among them)."""


DEFAULT_KIND = "planar"
"""The robot kind of a scenario that names none."""


def __getattr__(name: str) -> Any:
    if name == "ROBOT_KINDS":  # the registered kinds, read when asked: the specs load on the first lookup
        return tuple(robots())
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def defaults(robot_kind: str = DEFAULT_KIND, controller_kind: str | None = None) -> dict[str, Any]:
    """The complete default tree for a robot kind (and the controller's own keys): the common tree
    with the kind's spec's changes (:attr:`snake_mj.robots.spec.RobotSpec.defaults`).

    Raises:
        ScenarioError: naming ``robot.kind`` when no robot of that kind is registered.
    """
    spec = robot_spec(robot_kind)
    d = copy.deepcopy(COMMON)
    for k in spec.drops:
        del d[k]
    for key, value in spec.defaults.items():
        *path, leaf = key.split(".")
        table = d
        for part in path:
            table = table[part]
        table[leaf] = copy.deepcopy(value)
    if controller_kind is not None:
        d["controller"] = {"kind": controller_kind, **controller_defaults(controller_kind)}
    return d


def controller_class(kind: str) -> type[Controller]:
    """The controller class of a ``controller.kind`` (registry name or ``module:Class``; a
    ScenarioError naming the key when there is none)."""
    from controllers import ControllerNotFound, resolve

    try:
        return resolve(kind)
    except ControllerNotFound as e:
        raise ScenarioError("controller.kind", str(e)) from None


def controller_defaults(kind: str) -> dict[str, Any]:
    """Default keys of a controller (registry name or ``module:Class``)."""
    return controller_class(kind).param_defaults()


def _type_ok(default: Any, value: Any) -> bool:
    if isinstance(default, bool) or isinstance(value, bool):
        return isinstance(default, bool) and isinstance(value, bool)
    if isinstance(default, float):
        return isinstance(value, (int, float))
    if isinstance(default, int):
        return isinstance(value, int)
    if isinstance(default, str):
        return isinstance(value, str) or (default == "auto" and isinstance(value, (int, float)))
    if isinstance(default, list):
        if not isinstance(value, list) or not (
            not default or len(value) == len(default) or isinstance(default[0], str)
        ):
            return False
        return not default or all(_type_ok(default[0], x) for x in value)  # the elements' type too
    return type(default) is type(value)


def _is_numeric_array(v: Any) -> bool:
    """A non-empty list of numbers or of such lists (TOML arrays for vector or matrix gains)."""
    if not isinstance(v, list) or not v:
        return False
    return all((isinstance(x, (int, float)) and not isinstance(x, bool)) or _is_numeric_array(x) for x in v)


def _merge(base: dict[str, Any], over: dict[str, Any], prefix: str, open_keys: bool) -> None:
    for key, value in over.items():
        dotted = f"{prefix}{key}"
        if key not in base:
            if open_keys:
                base[key] = value
                continue
            raise ScenarioError(dotted, "unknown key")
        if isinstance(base[key], dict):
            if not isinstance(value, dict):
                raise ScenarioError(dotted, f"must be a table, got {value!r}")
            _merge(base[key], value, dotted + ".", open_keys and key == "controller")
            continue
        if prefix == "controller." and _is_numeric_array(value) and isinstance(base[key], (int, float, str)) \
                and not isinstance(base[key], bool):
            base[key] = value  # a gain given as a diagonal or a matrix: the controller's Params check its shape
            continue
        if not _type_ok(base[key], value):
            raise ScenarioError(dotted, f"bad value {value!r}: expected {type(base[key]).__name__} "
                                f"like {base[key]!r}")
        base[key] = float(value) if isinstance(base[key], float) and not isinstance(value, bool) else value


def parse_override(item: str) -> tuple[list[str], Any]:
    """``dotted.key=value`` → (path, value parsed as TOML; a bare word is a string)."""
    if "=" not in item:
        raise ScenarioError(item, "an override must look like dotted.key=value")
    key, raw = item.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise ScenarioError(item, "empty key in override")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        if raw.strip() and all(ch.isalnum() or ch in "-_." for ch in raw.strip()):
            value = raw.strip()
        else:
            raise ScenarioError(key, f"value {raw!r} is not valid TOML") from None
    return key.split("."), value


def _nest(path: list[str], value: Any) -> dict[str, Any]:
    out: dict[str, Any] = {path[-1]: value}
    for part in reversed(path[:-1]):
        out = {part: out}
    return out


def _deep_update(a: dict[str, Any], b: dict[str, Any]) -> None:
    for k, v in b.items():
        if isinstance(v, dict) and isinstance(a.get(k), dict):
            _deep_update(a[k], v)
        else:
            a[k] = v


def catalog_dir() -> Path:
    """Folder of the shipped scenario files."""
    return Path(str(resources.files("snake_mj.scenarios")))


def catalog_names() -> list[str]:
    """Names of the shipped scenarios, sorted."""
    return sorted(p.stem for p in catalog_dir().glob("*.toml"))


def load(name_or_path: str, overrides: list[str] | tuple[str, ...] = ()) -> Scenario:
    """Resolve a catalog name or a TOML path with ``--set`` overrides (see the module docstring).

    Raises:
        ScenarioError: unknown scenario, unknown key, bad value type, invalid TOML.
    """
    path = Path(name_or_path)
    if path.suffix == ".toml" and path.exists():
        try:
            text, source = path.read_text(), str(path)
        except (OSError, UnicodeDecodeError) as e:  # a folder, an unreadable or a binary file
            raise ScenarioError(str(path), f"cannot be read as a scenario file: {e}") from None
    elif (catalog_dir() / f"{name_or_path}.toml").exists():
        text, source = (catalog_dir() / f"{name_or_path}.toml").read_text(), f"catalog:{name_or_path}"
    else:
        raise ScenarioError(name_or_path, f"unknown scenario (catalog: {', '.join(catalog_names())})")
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(source, f"invalid TOML: {e}") from None
    parsed = [parse_override(item) for item in overrides]
    file_kind = raw.get("controller", {}).get("kind", "gait") if isinstance(raw.get("controller"), dict) else None
    new_kind = [v for p, v in parsed if p == ["controller", "kind"]]
    if new_kind and new_kind[-1] != file_kind:
        # another controller: the file's [controller] gains belong to its own kind; the new one
        # starts from its defaults plus the controller.* overrides given with it
        raw["controller"] = {}
    for p, v in parsed:
        _deep_update(raw, _nest(p, v))
    robot_kind = raw.get("robot", {}).get("kind", DEFAULT_KIND) if isinstance(raw.get("robot"), dict) else DEFAULT_KIND
    ctrl = raw.get("controller", {})
    ctrl_kind = ctrl.get("kind", "gait") if isinstance(ctrl, dict) else "gait"
    if not isinstance(ctrl_kind, str):
        raise ScenarioError("controller.kind", f"bad value {ctrl_kind!r}: expected a string")
    tree = defaults(str(robot_kind), ctrl_kind)
    _merge(tree, raw, "", open_keys=False)
    if not tree["name"]:
        tree["name"] = path.stem if source != f"catalog:{name_or_path}" else name_or_path
    validate(tree)
    check = robot_spec(str(robot_kind)).validate
    if check is not None:
        check(tree)
    return Scenario(tree, source)


__all__ = ["COMMON", "DEFAULT_KIND", "ENGINES", "ITERATIONS_MAX", "MUJOCO_SOLVERS", "N_LINKS_MAX", "PHYSICS_STEPS_MAX",
           "POSITION_MAX_M", "ROBOT_KINDS", "SEED_MAX", "SUBSTEPS_MAX", "Scenario", "catalog_dir", "catalog_names",
           "controller_class", "controller_defaults", "defaults", "load", "parse_override"]
