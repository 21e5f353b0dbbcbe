"""Invalid parameters raise ParameterError (a ValueError) naming the field and the value."""

from __future__ import annotations

import math

import pytest

from snake_mj.errors import ParameterError
from snake_mj.params import ChannelParams, FrictionWarning, GroundFriction, RobotParams


def _raises(field: str, value: object, factory, **kw) -> None:
    with pytest.raises(ParameterError) as ei:
        factory(**kw)
    assert isinstance(ei.value, ValueError)
    assert ei.value.field == field
    assert field in str(ei.value) and repr(value) in str(ei.value)


def test_book_defaults() -> None:
    r = RobotParams()  # Table 2.1
    assert (r.n, r.mass, r.link_length, r.inertia, r.offset) == (10, 1.0, 0.14, 1.6e-3, "neck")
    c = ChannelParams()  # Table 6.1
    assert (c.a, c.b, c.width, c.mu_fric, c.mu_tau) == (0.02, 0.1, 0.15, 0.5, 0.4)


@pytest.mark.parametrize("n", [1, 0, -3, 2.5, True])
def test_n_below_two(n) -> None:
    _raises("robot.n", n, RobotParams, n=n)


@pytest.mark.parametrize("name", ["mass", "half_length", "inertia", "torque_limit"])
@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_non_positive_robot(name: str, bad: float) -> None:
    _raises(f"robot.{name}", bad, RobotParams, **{name: bad})


def test_torque_limit_may_be_infinite() -> None:
    assert math.isinf(RobotParams(torque_limit=math.inf).torque_limit)


def test_unknown_offset() -> None:
    _raises("robot.offset", "tail", RobotParams, offset="tail")


@pytest.mark.parametrize("name", ["mass", "inertia", "half_length"])
def test_nan_robot(name: str) -> None:
    with pytest.raises(ParameterError, match=f"robot.{name} = nan"):
        RobotParams(**{name: math.nan})


@pytest.mark.parametrize("name", ["ct", "cn", "mu_t", "mu_n"])
def test_negative_friction(name: str) -> None:
    _raises(f"friction.{name}", -0.1, GroundFriction, **{name: -0.1})


def test_nan_friction() -> None:
    with pytest.raises(ParameterError, match="friction.cn = nan"):
        GroundFriction(cn=math.nan)


def test_unknown_law() -> None:
    _raises("friction.law", "stribeck", GroundFriction, law="stribeck")


def test_cn_not_above_ct_warns_but_is_allowed() -> None:
    with pytest.warns(FrictionWarning, match="cannot propel"):
        f = GroundFriction(ct=3.0, cn=3.0)
    assert f.cn == 3.0
    with pytest.warns(FrictionWarning):
        GroundFriction(law="coulomb", mu_t=0.5, mu_n=0.2)


def test_channel_narrower_than_link() -> None:
    _raises("channel.width", 0.04, ChannelParams, width=0.04)  # d <= 2a


@pytest.mark.parametrize("name", ["a", "b", "modulus", "r_rub"])
def test_non_positive_channel(name: str) -> None:
    _raises(f"channel.{name}", 0.0, ChannelParams, **{name: 0.0})


@pytest.mark.parametrize("name", ["mu_fric", "mu_tau"])
def test_negative_channel_coefficients(name: str) -> None:
    _raises(f"channel.{name}", -0.5, ChannelParams, **{name: -0.5})


def test_nan_channel() -> None:
    with pytest.raises(ParameterError, match="channel.width = nan"):
        ChannelParams(width=math.nan)


def test_unknown_wall_law() -> None:
    _raises("channel.wall_law", "sticky", ChannelParams, wall_law="sticky")
