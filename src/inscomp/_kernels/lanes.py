"""Four float64 lanes in one LLVM vector, for kernels that advance several axes at once.

The per-sample recursions of inscomp are serial in time (each sample feeds the next) but
independent across axes. A scalar loop runs each axis's chain of dependent operations one
after the other; with the axes in the lanes of one ``<4 x double>`` vector every operation
advances all of them in one instruction. numba has no vector type of its own (and keeps
LLVM's straight-line vectoriser off), so this module gives it one:

``Vec4`` (numba type ``vec4_t``)
    A value in registers, made by :func:`vec4` from a 4-tuple of floats or by :func:`splat`,
    read back one lane at a time by :func:`lane`. ``+``, ``-``, ``*`` and unary ``-`` work
    lane by lane, a number on either side standing for itself in every lane; ``max`` and
    ``min`` are Python's per lane. These are IEEE operations with no fused multiply-add, so
    a scalar helper written with them computes in each lane exactly what it computes on
    floats: the same function serves both (the vector kernels call the scalar kernels'
    helpers).
:func:`gather`, :func:`scatter`, :func:`gather1`, :func:`gather_col`, :func:`scatter_col`
    Lanes ``0..nl-1`` from or into ``nl`` consecutive axes: of a row of an ``(n, k)`` array,
    of a 1-d array, of a column of per-axis state rows (unused lanes are not written).

Fail-safe
---------
The vector type reaches LLVM through intrinsics named by their mangled types
(``llvm.masked.load.v4f64.p0v4f64``...), which a numba/llvmlite release may reject (a new
LLVM with other pointer types, for instance). So no kernel takes the vector path unchecked:
every kernel built on this module has a scalar twin (the same helpers on floats, the same
numbers bit for bit), and :func:`enabled` decides once per process, at the first use of such
a kernel, which of the two runs. It compiles and runs a small kernel on every intrinsic here
and the checks the kernel modules registered with :func:`register_check` (each runs the
vector kernels and their scalar twins on a tiny input and compares the bits); any
exception, or any difference, selects the scalar kernels for the rest of the process with
one :class:`LanesFallbackWarning` naming the numba and llvmlite versions. The environment
variable ``INSCOMP_LANES=0`` selects the scalar kernels without a check (or a warning).

Only kernels use this module; nothing here is public.
"""

from __future__ import annotations

import operator
import os
import warnings

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic, models, overload, register_model

__all__ = ["vec4_t", "vec4", "splat", "lane", "vmax", "vmin", "load_flat", "store_flat", "gather",
           "gather1", "scatter", "gather_col", "scatter_col", "LANES", "ENV_VAR",
           "LanesFallbackWarning", "enabled", "force", "register_check"]

#: Lanes per vector: the vector kernels advance this many axes at once, and the thesis law's
#: tables hold the axes of a group lane-major (``(groups, L + 1, 6, LANES)``), so a saved
#: stream state depends on it (:mod:`inscomp.thesis.online` records it and refuses another).
#: The helpers below (:func:`vec4`, :func:`gather`...) are written out for four lanes: with
#: another value they no longer type, the check of :func:`enabled` fails and the scalar
#: kernels run.
LANES = 4
#: Environment variable: ``0`` selects the scalar kernels (no vector code is compiled).
ENV_VAR = "INSCOMP_LANES"

_VEC = ir.VectorType(ir.DoubleType(), LANES)
_I32 = ir.IntType(32)


class Vec4Type(types.Type):
    """numba type of four float64 lanes held as one LLVM vector."""

    def __init__(self):
        super().__init__(name="Vec4")


vec4_t = Vec4Type()


@register_model(Vec4Type)
class _Vec4Model(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _VEC)


def _is_number(t) -> bool:
    return isinstance(t, (types.Float, types.Integer))


@intrinsic
def vec4(typingctx, values):
    """The vector of a 4-tuple of numbers (lane ``i`` = ``values[i]`` as float64)."""
    if not isinstance(values, types.BaseTuple) or len(values) != LANES \
            or not all(_is_number(t) for t in values):
        return None

    def codegen(context, builder, sig, args):
        vec = ir.Constant(_VEC, ir.Undefined)
        for i, t in enumerate(values):
            x = context.cast(builder, builder.extract_value(args[0], i), t, types.float64)
            vec = builder.insert_element(vec, x, ir.Constant(_I32, i))
        return vec

    return vec4_t(values), codegen


@intrinsic
def splat(typingctx, x):
    """The vector with ``x`` in every lane."""
    if not _is_number(x):
        return None

    def codegen(context, builder, sig, args):
        value = context.cast(builder, args[0], x, types.float64)
        vec = ir.Constant(_VEC, ir.Undefined)
        for i in range(LANES):
            vec = builder.insert_element(vec, value, ir.Constant(_I32, i))
        return vec

    return vec4_t(x), codegen


@intrinsic
def lane(typingctx, v, i):
    """Lane ``i`` (0..3) of ``v``."""
    if v != vec4_t or not isinstance(i, types.Integer):
        return None

    def codegen(context, builder, sig, args):
        return builder.extract_element(args[0], builder.trunc(args[1], _I32)
                                       if args[1].type.width > 32 else args[1])

    return types.float64(v, i), codegen


def _lanewise(build):
    @intrinsic
    def op(typingctx, a, b):
        if a != vec4_t or b != vec4_t:
            return None

        def codegen(context, builder, sig, args):
            return build(builder, args[0], args[1])

        return vec4_t(a, b), codegen

    return op


_vadd = _lanewise(lambda b, x, y: b.fadd(x, y))
_vsub = _lanewise(lambda b, x, y: b.fsub(x, y))
_vmul = _lanewise(lambda b, x, y: b.fmul(x, y))
#: ``max(a, b)`` per lane with Python's rule: ``b`` where ``b > a``, else ``a``.
vmax = _lanewise(lambda b, x, y: b.select(b.fcmp_ordered(">", y, x), y, x))
#: ``min(a, b)`` per lane with Python's rule: ``b`` where ``b < a``, else ``a``.
vmin = _lanewise(lambda b, x, y: b.select(b.fcmp_ordered("<", y, x), y, x))


def _operator(impl):
    """Overload of a binary operator on vectors; a number on either side is splat."""
    def typer(a, b):
        if a == vec4_t and b == vec4_t:
            return lambda a, b: impl(a, b)
        if a == vec4_t and _is_number(b):
            return lambda a, b: impl(a, splat(b))
        if _is_number(a) and b == vec4_t:
            return lambda a, b: impl(splat(a), b)
    return typer


@intrinsic
def _vneg(typingctx, a):
    if a != vec4_t:
        return None

    def codegen(context, builder, sig, args):
        return builder.fneg(args[0])

    return vec4_t(a), codegen


@overload(operator.neg)
def _neg(a):
    if a == vec4_t:
        return lambda a: _vneg(a)


def _extreme(impl):
    def typer(a, b):
        if a == vec4_t and b == vec4_t:
            return lambda a, b: impl(a, b)
    return typer


for _op, _impl in ((operator.add, _vadd), (operator.iadd, _vadd), (operator.sub, _vsub),
                   (operator.isub, _vsub), (operator.mul, _vmul), (operator.imul, _vmul)):
    overload(_op)(_operator(_impl))
overload(max)(_extreme(vmax))
overload(min)(_extreme(vmin))


def _lane_mask(builder, nl):
    """``<i1 x 4>``: lane < nl."""
    idx = ir.Constant(ir.VectorType(ir.IntType(64), LANES), list(range(LANES)))
    n = builder.insert_element(ir.Constant(ir.VectorType(ir.IntType(64), LANES), ir.Undefined),
                               nl, ir.Constant(_I32, 0))
    n = builder.shuffle_vector(n, n, ir.Constant(ir.VectorType(_I32, LANES), [0] * LANES))
    return builder.icmp_signed("<", idx, n)


def _element_pointer(context, builder, aryty, ary, offset):
    """Pointer to element ``offset`` of the data of a C-contiguous array, as ``<4 x double>*``."""
    arr = context.make_array(aryty)(context, builder, ary)
    ptr = builder.gep(arr.data, [offset])
    return builder.bitcast(ptr, _VEC.as_pointer())


def _masked(name, builder, module_args, types_):
    fnty = ir.FunctionType(*types_)
    fn = cgutils.get_or_insert_function(builder.module, fnty, name)
    return builder.call(fn, module_args)


@intrinsic
def load_flat(typingctx, a, offset, nl):
    """Lanes ``0..nl-1`` from the ``nl`` consecutive elements of a C-contiguous float64
    array starting at flat index ``offset`` (a masked load: nothing beyond is read); the
    other lanes are 0.0."""
    if not (isinstance(a, types.Array) and a.dtype == types.float64 and a.layout == "C"
            and isinstance(offset, types.Integer) and isinstance(nl, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        ptr = _element_pointer(context, builder, sig.args[0], args[0], args[1])
        mask = _lane_mask(builder, context.cast(builder, args[2], sig.args[2], types.int64))
        return _masked("llvm.masked.load.v4f64.p0v4f64", builder,
                       [ptr, ir.Constant(_I32, 8), mask, ir.Constant(_VEC, [0.0] * LANES)],
                       (_VEC, [_VEC.as_pointer(), _I32, mask.type, _VEC]))

    return vec4_t(a, offset, nl), codegen


@intrinsic
def store_flat(typingctx, a, offset, nl, v):
    """Write lanes ``0..nl-1`` of ``v`` to the ``nl`` consecutive elements of a C-contiguous
    float64 array starting at flat index ``offset`` (a masked store)."""
    if not (isinstance(a, types.Array) and a.dtype == types.float64 and a.layout == "C"
            and isinstance(offset, types.Integer) and isinstance(nl, types.Integer)
            and v == vec4_t):
        return None

    def codegen(context, builder, sig, args):
        ptr = _element_pointer(context, builder, sig.args[0], args[0], args[1])
        mask = _lane_mask(builder, context.cast(builder, args[2], sig.args[2], types.int64))
        _masked("llvm.masked.store.v4f64.p0v4f64", builder,
                [args[3], ptr, ir.Constant(_I32, 8), mask],
                (ir.VoidType(), [_VEC, _VEC.as_pointer(), _I32, mask.type]))
        return context.get_dummy_value()

    return types.none(a, offset, nl, v), codegen


def gather(a, i, j0, nl):
    """``a[i, j0:j0 + nl]`` of an ``(n, k)`` array in lanes ``0..nl-1`` (``nl`` 1..4), for
    kernels: one masked vector load where ``a`` is C-contiguous; otherwise element by
    element, the other lanes repeating the last axis. A kernel's unused lanes compute on
    whatever they hold and are never written back."""
    raise NotImplementedError("for numba kernels")


@overload(gather, inline="always")
def _gather(a, i, j0, nl):
    if isinstance(a, types.Array) and a.layout == "C" and a.dtype == types.float64:
        return lambda a, i, j0, nl: load_flat(a, i * a.shape[1] + j0, nl)

    def by_element(a, i, j0, nl):
        last = j0 + nl - 1
        return vec4((a[i, j0], a[i, min(j0 + 1, last)], a[i, min(j0 + 2, last)],
                     a[i, min(j0 + 3, last)]))
    return by_element


def scatter(a, i, j0, nl, v):
    """Write lanes ``0..nl-1`` of ``v`` into ``a[i, j0:j0 + nl]``, for kernels (one masked
    vector store where ``a`` is C-contiguous)."""
    raise NotImplementedError("for numba kernels")


@overload(scatter, inline="always")
def _scatter(a, i, j0, nl, v):
    if isinstance(a, types.Array) and a.layout == "C" and a.dtype == types.float64:
        return lambda a, i, j0, nl, v: store_flat(a, i * a.shape[1] + j0, nl, v)

    def by_element(a, i, j0, nl, v):
        a[i, j0] = lane(v, 0)
        if nl > 1:
            a[i, j0 + 1] = lane(v, 1)
        if nl > 2:
            a[i, j0 + 2] = lane(v, 2)
        if nl > 3:
            a[i, j0 + 3] = lane(v, 3)
    return by_element


@njit(cache=True, inline="always")
def gather1(a, j0, nl):
    """``a[j0:j0 + nl]`` of a 1-d array in lanes ``0..nl-1``, 0.0 in the others."""
    return vec4((a[j0],
                 a[j0 + 1] if nl > 1 else 0.0,
                 a[j0 + 2] if nl > 2 else 0.0,
                 a[j0 + 3] if nl > 3 else 0.0))


@njit(cache=True, inline="always")
def gather_col(st, c, j0, nl):
    """Column ``c`` of the per-axis state rows ``st[j0:j0 + nl]`` in the lanes."""
    return vec4((st[j0, c],
                 st[j0 + 1, c] if nl > 1 else 0.0,
                 st[j0 + 2, c] if nl > 2 else 0.0,
                 st[j0 + 3, c] if nl > 3 else 0.0))


@njit(cache=True, inline="always")
def scatter_col(st, c, j0, nl, v):
    """Write lanes ``0..nl-1`` of ``v`` into column ``c`` of ``st[j0:j0 + nl]``."""
    for q in range(nl):
        st[j0 + q, c] = lane(v, q)


# --------------------------------------------------------------------------------------------
# Fail-safe: which path the kernels take
# --------------------------------------------------------------------------------------------

class LanesFallbackWarning(RuntimeWarning):
    """The vector kernels were rejected by this numba/llvmlite; the scalar kernels run."""


#: Checks registered by the kernel modules: callables that run vector kernels and their
#: scalar twins on a tiny input and return whether every number agrees bit for bit.
_checks: list = []
#: Checks already passed in this process.
_passed: set = set()
#: The decision: None until the first use (or after :func:`force` with None).
_decided: bool | None = None


def register_check(check):
    """Register ``check`` (a callable with no argument returning a bool) to be passed before
    any vector kernel runs; returns it, so that it can decorate the check."""
    _checks.append(check)
    return check


def force(use_vectors: bool | None) -> bool | None:
    """Select the path for this process: True the vector kernels (unchecked), False the
    scalar ones, None decide again at the next use (environment and checks). Returns the
    previous decision. For tests and benchmarks."""
    global _decided
    previous, _decided = _decided, use_vectors
    if use_vectors is None:
        _passed.clear()
    return previous


def enabled() -> bool:
    """Whether the kernels take the vector path: decided at the first call of the process.

    False when ``INSCOMP_LANES=0``, or when compiling or running the vector path on a tiny
    input fails or gives other numbers than the scalar path; then one
    :class:`LanesFallbackWarning` says so, and every kernel takes its scalar twin (the same
    numbers, slower). Checks registered later are run at the next call.
    """
    global _decided
    if _decided is None:
        _decided = os.environ.get(ENV_VAR, "").strip() != "0"
    if _decided and len(_passed) < len(_checks) + 1:
        reason = _run_checks()
        if reason is not None:
            _decided = False
            import llvmlite
            import numba

            warnings.warn(f"inscomp: the {LANES}-lane vector kernels do not work with numba "
                          f"{numba.__version__} and llvmlite {llvmlite.__version__} ({reason}); "
                          f"using the scalar kernels instead (the same numbers, slower). Set "
                          f"{ENV_VAR}=0 to select them without this check.",
                          LanesFallbackWarning, stacklevel=3)
    return _decided


def _run_checks() -> str | None:
    """Run the checks not yet passed; the reason of the first failure, or None."""
    for check in (_check_intrinsics, *_checks):
        if check in _passed:
            continue
        name = getattr(check, "__qualname__", repr(check))
        try:
            ok = check()
        except Exception as exc:  # noqa: BLE001 - any failure of the toolchain falls back
            text = str(exc).strip().splitlines()
            return f"{name}: {type(exc).__name__}: {text[0] if text else ''}"[:300]
        if not ok:
            return f"{name}: the vector path gave other numbers than the scalar path"
        _passed.add(check)
    return None


@njit(cache=True)
def _intrinsics_kernel(a, b, st, out, out_st):
    """Every helper of this module once, on rows of ``a`` ``(n, 5)`` (a full group and a
    partial one), ``b`` ``(5,)`` and the state rows ``st`` ``(5, 2)``."""
    n, k = a.shape
    for j0 in range(0, k, LANES):
        nl = min(LANES, k - j0)
        acc = splat(0.5) + gather1(b, j0, nl) * gather_col(st, 0, j0, nl)
        for i in range(n):
            x = gather(a, i, j0, nl)
            y = -(x * 2.0 - acc) + vec4((1.0, 2, 3.0, 4.0)) * splat(lane(x, 0))
            acc = max(acc, y) + min(x, 1.0 * acc)
            acc -= 0.25 * x
            scatter(out, i, j0, nl, acc)
        store_flat(out_st, 2 * j0, nl, load_flat(out_st, 2 * j0, nl) + acc)
        scatter_col(st, 1, j0, nl, acc)


def _intrinsics_reference(a, b, st, out, out_st):
    """:func:`_intrinsics_kernel` one axis at a time, on floats."""
    n, k = a.shape
    for j in range(k):
        g0 = j - j % LANES
        acc = 0.5 + b[j] * st[j, 0]
        for i in range(n):
            x = a[i, j]
            y = -(x * 2.0 - acc) + float(j % LANES + 1) * a[i, g0]
            acc = (y if y > acc else acc) + (1.0 * acc if 1.0 * acc < x else x)
            acc -= 0.25 * x
            out[i, j] = acc
        out_st.flat[2 * g0 + j % LANES] += acc
        st[j, 1] = acc


def _check_intrinsics() -> bool:
    rng = np.random.default_rng(4)
    a, b, st = rng.normal(size=(7, 5)), rng.normal(size=5), rng.normal(size=(5, 2))
    out, out_st = np.zeros((7, 5)), rng.normal(size=(5, 2))
    ref = (a, b, st.copy(), out.copy(), out_st.copy())
    _intrinsics_kernel(a, b, st, out, out_st)
    _intrinsics_reference(*ref)
    return all(np.array_equal(x, y) for x, y in zip((st, out, out_st), ref[2:], strict=True))
