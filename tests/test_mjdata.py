"""The mjData's contact arrays read from compiled code (snake_mj/plant/_mjdata.py), which the loop's
compiled blocks on the MuJoCo channel use for the walls' update before every physics step: the
offsets agree with the bindings on live data with contacts, the walls' update from them equals the
Python path's (the bindings' contact views) bit for bit, and a layout that the live data does not
confirm is refused (no block)."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from snake_mj import build, runner
from snake_mj.plant import _mjdata
from snake_mj.robots.snake.plant._channel_kernel import update_walls, update_walls_at
from snake_mj.scenarios import load


@pytest.fixture(scope="module")
def plant():
    """The MuJoCo channel plant after 2 s of C8 (ch6-channel): four links touching the walls."""
    a = build.assemble(load("ch6-channel"), "mujoco", duration_s=2.0)
    assert runner.run_loop(a).status == "completed"
    p = a.plant
    assert p.data.ncon > 0 and p.data.nefc > 0  # contacts to read
    return p


def test_the_offsets_read_what_the_bindings_report(plant) -> None:
    d = plant.data
    lay = _mjdata.contact_layout(d)
    assert lay is not None
    assert _mjdata.contact_count(d._address, lay) == d.ncon
    assert lay[_mjdata.CONTACT_SIZE] == d.contact.geom.strides[0]


def test_the_walls_from_the_mjdata_equal_the_walls_from_the_bindings(plant) -> None:
    """update_walls_at (the block's) and update_walls (the Python path's, on data.contact's views)
    write the same applied forces, stiffnesses and friction, bit for bit."""
    d, lay = plant.data, _mjdata.contact_layout(plant.data)
    outs = []
    for at in (False, True):
        xfrc, solref, friction = d.xfrc_applied.copy(), plant._pair_solref.copy(), plant._pair_friction.copy()
        xfrc[:] = 0.0
        if at:
            update_walls_at(d._address, lay, d.qpos, d.qvel, xfrc, solref, friction, plant._wall_cst, plant._wall_idx)
        else:
            con = d.contact
            update_walls(d.qpos, d.qvel, con.geom, con.efc_address, d.efc_force, xfrc, solref, friction,
                         plant._wall_cst, plant._wall_idx)
        outs.append((xfrc, solref, friction))
    for a, b in zip(*outs, strict=True):
        assert a.tobytes() == b.tobytes()
    assert np.any(outs[0][0][:, 1] != 0.0)  # the applied wall law acted: normal forces were read


def test_the_channels_health_from_the_mjdata_equals_the_health_from_the_bindings(plant) -> None:
    """chain_health_at (what a block reads after its lead period on the channel) gives the
    health() of the bindings' contact views: the wall forces' sum to the bit, NaN and warnings."""
    from snake_mj.robots.snake.plant._kernels import chain_health_at

    d = plant.data
    total, nan, warnings = chain_health_at(d._address, _mjdata.contact_layout(d), plant.geom_to_link, d.qpos, d.qvel,
                                           plant._warn_number, np.empty(plant.n))
    w0 = plant._warn0
    h = plant.health()
    plant._warn0 = w0
    assert total == h.extra["wall_force_total_n"] and total > 0.0
    assert (nan, warnings - w0) == (h.nan, h.warnings)
    probe, health = plant._block_probe()
    out = np.array([1.0, np.nan, 0.0, np.nan, float(nan), float(warnings), 0.0, total])
    assert health(out) == h and probe[2] is plant.geom_to_link


def test_a_layout_the_live_data_does_not_confirm_is_refused(plant, monkeypatch) -> None:
    real = _mjdata._struct

    def shifted(name: str):  # every mjData field one int further on: a header that is not the library's
        s = real(name)
        if name != "mjData":
            return s
        return type(name, (ctypes.Structure,), {"_fields_": [("pad", ctypes.c_int), *s._fields_]})

    monkeypatch.setattr(_mjdata, "_struct", shifted)
    assert _mjdata.contact_layout(plant.data) is None
    assert plant._block_walls() is None and plant.compiled_plant() is None  # the plant then offers no block


@pytest.fixture
def planar():
    """The MuJoCo planar snake after 0.3 s of C1 (ch2-baseline): every link on the ground."""
    a = build.assemble(load("ch2-baseline"), "mujoco", duration_s=0.3)
    assert runner.run_loop(a).status == "completed"
    return a.plant


def test_the_planar_health_from_the_mjdata_equals_the_health_from_the_bindings(planar) -> None:
    """planar_health_at (the health a block reads after its lead period, and health()'s own) and
    the bindings' contact views give the same health at every step of 0.2 s, warnings included;
    without contact, health() is the reference path's."""
    import mujoco

    p = planar
    tau = np.linspace(-2.0, 2.0, p.n_inputs)
    for _ in range(200):
        p.step(tau)
        w0 = p._warn0
        from_mjdata = p._health_compiled()
        p._warn0 = w0
        assert p.data.ncon > 0 and from_mjdata == p._health_bindings()
    p.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number += 2  # warnings since the last health()
    assert p._health_compiled().warnings == 2 and p._health_compiled().warnings == 0
    d = p.data
    d.qpos[p.q_z] += 0.05
    mujoco.mj_forward(p.model, d)
    assert d.ncon == 0 and p._health_compiled() == p._health_reference()
    assert p._health_compiled().links_without_contact == p.n


def test_a_planar_plant_without_a_confirmed_layout_reads_its_health_from_the_bindings(planar, monkeypatch) -> None:
    monkeypatch.setattr(planar, "_health_layout", False)  # the live data did not confirm the layout
    assert planar.data.ncon > 0
    w0 = planar._warn0
    h = planar.health()
    planar._warn0 = w0
    assert h == planar._health_bindings()
    c = planar.compiled_plant()
    assert c is not None and c.health is None  # a block, with no lead period
