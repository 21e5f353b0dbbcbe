"""MuJoCo's contact arrays read from compiled code (private): where ``ncon``, ``contact`` and
``efc_force`` sit in an ``mjData``, and loads of an int, a pointer and a double at an address.

The loop's compiled blocks (:mod:`snake_mj.blocks`) step MuJoCo through ``mj_step``'s C function;
the channel's walls need, before every physics step, the normal force of each link's wall contact
at the step before. The contacts and the constraint forces live in MuJoCo's arena, at addresses
that change with every step, so the Python side (``data.contact``, ``data.efc_force``) cannot hand
them to a block once: the block reads ``d->ncon``, ``d->contact`` and ``d->efc_force`` itself.

Their offsets come from the structs' declarations that the ``mujoco`` package ships
(``mujoco.introspect``, the headers' field lists) laid out as C lays them out (``ctypes``), and
are trusted only when they agree, on the live data, with what the bindings report: the scalars
``ncon`` and ``nefc``, the pointers of arrays the bindings expose on both sides of ``contact``
(``cfrc_ext`` before it, ``efc_force``, ``efc_type`` after it) and the stride and field offsets of
``data.contact``'s views when there are contacts. Otherwise :func:`contact_layout` gives None and
the plant offers no block (every period in Python).
"""

from __future__ import annotations

import ctypes
from functools import cache

import numba
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

_SCALARS = {"mjtNum": ctypes.c_double, "int": ctypes.c_int, "mjtSize": ctypes.c_int64, "size_t": ctypes.c_size_t,
            "uintptr_t": ctypes.c_size_t, "uint64_t": ctypes.c_uint64, "mjtBool": ctypes.c_ubyte,
            "mjtByte": ctypes.c_ubyte, "float": ctypes.c_float}
NCON, CONTACT, EFC_FORCE, CONTACT_SIZE, CONTACT_GEOM, CONTACT_EFC_ADDRESS = range(6)
"""Entries of :func:`contact_layout`'s array (byte offsets; ``CONTACT_SIZE``: sizeof(mjContact))."""


def _ctype(t, structs):
    from mujoco.introspect import ast_nodes

    if isinstance(t, ast_nodes.PointerType):
        return ctypes.c_void_p
    if isinstance(t, ast_nodes.ArrayType):
        return _ctype(t.inner_type, structs) * int(np.prod(t.extents))
    if t.name in _SCALARS:
        return _SCALARS[t.name]
    if t.name in structs:
        return _struct(t.name)
    raise KeyError(t.name)


@cache
def _struct(name: str) -> type[ctypes.Structure]:
    """The ctypes layout of MuJoCo struct ``name`` from ``mujoco.introspect`` (KeyError: a field
    whose type is not a plain scalar, pointer, array or struct)."""
    from mujoco.introspect import ast_nodes, structs

    decl = structs.STRUCTS[name]
    fields = []
    for f in decl.fields:
        if not isinstance(f, ast_nodes.StructFieldDecl):
            raise KeyError(f"{name}: {type(f).__name__}")
        fields.append((f.name, _ctype(f.type, structs.STRUCTS)))
    return type(name, (ctypes.Structure,), {"_fields_": fields})


def _pointer_at(address: int) -> int:
    return ctypes.c_void_p.from_address(address).value or 0


def contact_layout(data) -> np.ndarray | None:
    """The byte offsets of ``ncon``, ``contact`` and ``efc_force`` in ``data``'s mjData, the size
    of an mjContact and the offsets of its ``geom`` and ``efc_address`` (int64, :data:`NCON` …),
    or None when the declared layout does not match the live data (module docstring)."""
    try:
        D, C = _struct("mjData"), _struct("mjContact")
    except (ImportError, KeyError, AttributeError):
        return None
    base = int(data._address)
    at = lambda field: base + getattr(D, field).offset  # noqa: E731
    ok = (ctypes.c_int.from_address(at("ncon")).value == data.ncon
          and ctypes.c_int.from_address(at("nefc")).value == data.nefc
          and _pointer_at(at("cfrc_ext")) == data.cfrc_ext.ctypes.data
          and _pointer_at(at("xfrc_applied")) == data.xfrc_applied.ctypes.data)
    if data.nefc:
        ok = ok and _pointer_at(at("efc_force")) == data.efc_force.ctypes.data
        ok = ok and _pointer_at(at("efc_type")) == data.efc_type.ctypes.data
    if data.ncon:
        con = data.contact
        first = _pointer_at(at("contact"))
        ok = (ok and con.geom.strides[0] == ctypes.sizeof(C) and con.geom.ctypes.data == first + C.geom.offset
              and con.efc_address.ctypes.data == first + C.efc_address.offset)
    if not ok:
        return None
    return np.array([D.ncon.offset, D.contact.offset, D.efc_force.offset, ctypes.sizeof(C), C.geom.offset,
                     C.efc_address.offset], dtype=np.int64)


@intrinsic
def load_int(typingctx, address):
    """The C ``int`` at ``address`` (as int64). Compiled code only."""
    def codegen(context, builder, sig, args):
        ptr = builder.inttoptr(args[0], ir.IntType(32).as_pointer())
        return builder.sext(builder.load(ptr), ir.IntType(64))
    return types.int64(types.int64), codegen


@intrinsic
def load_pointer(typingctx, address):
    """The pointer at ``address`` (as int64). Compiled code only."""
    def codegen(context, builder, sig, args):
        ptr = builder.inttoptr(args[0], ir.IntType(64).as_pointer())
        return builder.load(ptr)
    return types.int64(types.int64), codegen


@intrinsic
def load_double(typingctx, address):
    """The C ``double`` at ``address``. Compiled code only."""
    def codegen(context, builder, sig, args):
        ptr = builder.inttoptr(args[0], ir.DoubleType().as_pointer())
        return builder.load(ptr)
    return types.float64(types.int64), codegen


@intrinsic
def call_pp(typingctx, function, first, second):
    """Call the C function ``void f(void*, void*)`` at address ``function`` with the addresses
    ``first``, ``second`` (MuJoCo's ``mj_step(m, d)``: :func:`snake_mj.plant.mujoco.mj_step_address`).
    A ctypes function object as a compiled function's argument costs its dispatch about 4.5 µs a
    call (numba types it in Python every time); an address is an int. Compiled code only."""
    def codegen(context, builder, sig, args):
        void_p = ir.IntType(8).as_pointer()
        fn = builder.inttoptr(args[0], ir.FunctionType(ir.VoidType(), [void_p, void_p]).as_pointer())
        builder.call(fn, [builder.inttoptr(args[1], void_p), builder.inttoptr(args[2], void_p)])
        return context.get_dummy_value()
    return types.void(types.int64, types.int64, types.int64), codegen


@numba.njit(cache=True)
def contact_count(d_addr: int, lay: np.ndarray) -> int:
    """``d->ncon`` (a test's check of the loads against the bindings)."""
    return load_int(d_addr + lay[NCON])


__all__ = ["CONTACT", "CONTACT_EFC_ADDRESS", "CONTACT_GEOM", "CONTACT_SIZE", "EFC_FORCE", "NCON", "call_pp",
           "contact_count", "contact_layout", "load_double", "load_int", "load_pointer"]
