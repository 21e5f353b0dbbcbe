"""Small dense linear algebra for the compiled controller steps (private).

numba's LAPACK calls copy their inputs, query workspaces and check them: for the 9×9 and 10×10
matrices of a control step that overhead is most of their cost, so these loops replace them in
compiled code (:mod:`controllers._tdc_kernel`). Each function is ``register_jitable``: plain
Python when called from Python, compiled into a compiled caller. The ``*_into`` forms write into
arrays the caller owns, so that a compiled step allocates its scratch once.
"""

from __future__ import annotations

import numpy as np
from numba.extending import overload, register_jitable


@register_jitable
def cholesky(A):
    """Lower L with L Lᵀ = A (A symmetric positive definite; NaN where it is not)."""
    n = A.shape[0]
    L = np.zeros((n, n))
    cholesky_into(A, L)
    return L


@register_jitable
def cholesky_into(A, L):
    """:func:`cholesky` into the lower triangle of ``L`` (its upper triangle neither read nor written)."""
    n = A.shape[0]
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        d = np.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, n):
            acc = A[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / d


@register_jitable
def chol_solve(L, b):
    """x with L Lᵀ x = b."""
    n = L.shape[0]
    x = np.empty(n)
    chol_solve_into(L, b, np.empty(n), x)
    return x


@register_jitable
def chol_solve_into(L, b, y, x):
    """:func:`chol_solve` into ``x``, with ``y`` (length n) for the forward solve's result."""
    n = L.shape[0]
    for i in range(n):
        acc = b[i]
        for k in range(i):
            acc -= L[i, k] * y[k]
        y[i] = acc / L[i, i]
    for i in range(n - 1, -1, -1):
        acc = y[i]
        for k in range(i + 1, n):
            acc -= L[k, i] * x[k]
        x[i] = acc / L[i, i]


@register_jitable
def extreme_eigenvalues(S):
    """(smallest, largest) eigenvalue of the symmetric matrix S: Householder reduction to a
    tridiagonal T (the same eigenvalues), then bisection on Sturm counts (the number of negative
    pivots of T − x I = the number of eigenvalues below x) down to adjacent floating-point numbers."""
    n = S.shape[0]
    A = S.copy()
    v = np.empty(n)
    p = np.empty(n)
    for k in range(n - 2):  # zero column k below the subdiagonal: A ← H A H, H = I − 2 v vᵀ / vᵀv
        sq = 0.0
        for i in range(k + 1, n):
            sq += A[i, k] * A[i, k]
        if sq == 0.0:
            continue
        alpha = -np.sqrt(sq) if A[k + 1, k] >= 0.0 else np.sqrt(sq)
        vv = 0.0
        for i in range(k + 1, n):
            v[i] = A[i, k]
        v[k + 1] -= alpha
        for i in range(k + 1, n):
            vv += v[i] * v[i]
        if vv == 0.0:
            continue
        beta = 2.0 / vv
        for i in range(k + 1, n):  # p = β A v, then q = p − (β vᵀp / 2) v, A ← A − v qᵀ − q vᵀ
            acc = 0.0
            for j in range(k + 1, n):
                acc += A[i, j] * v[j]
            p[i] = beta * acc
        K = 0.0
        for i in range(k + 1, n):
            K += v[i] * p[i]
        K *= 0.5 * beta
        for i in range(k + 1, n):
            p[i] -= K * v[i]
        for i in range(k + 1, n):
            for j in range(k + 1, n):
                A[i, j] -= v[i] * p[j] + p[i] * v[j]
        A[k + 1, k] = alpha
        A[k, k + 1] = alpha
    d = np.empty(n)
    e2 = np.zeros(n)
    lo = np.inf
    hi = -np.inf
    for i in range(n):  # Gershgorin bounds of T
        d[i] = A[i, i]
        r = 0.0
        if i > 0:
            r += abs(A[i, i - 1])
            e2[i] = A[i, i - 1] * A[i, i - 1]
        if i < n - 1:
            r += abs(A[i + 1, i])
        lo = min(lo, d[i] - r)
        hi = max(hi, d[i] + r)
    pivmin = 1e-300 * max(1.0, np.max(e2))
    # bisect both ends at once: λ_1 = the smallest x with count(x) ≥ 1, λ_n with count(x) ≥ n
    a1, b1, a2, b2 = lo, hi, lo, hi
    for _ in range(200):
        m1 = 0.5 * (a1 + b1)
        m2 = 0.5 * (a2 + b2)
        done1 = m1 <= a1 or m1 >= b1
        done2 = m2 <= a2 or m2 >= b2
        if done1 and done2:
            break
        c1 = 0
        c2 = 0
        q1 = d[0] - m1
        q2 = d[0] - m2
        for i in range(n):
            if i > 0:
                q1 = d[i] - m1 - e2[i] / q1
                q2 = d[i] - m2 - e2[i] / q2
            if abs(q1) < pivmin:
                q1 = -pivmin
            if abs(q2) < pivmin:
                q2 = -pivmin
            if q1 < 0.0:
                c1 += 1
            if q2 < 0.0:
                c2 += 1
        if not done1:
            if c1 >= 1:
                b1 = m1
            else:
                a1 = m1
        if not done2:
            if c2 >= n:
                b2 = m2
            else:
                a2 = m2
    return 0.5 * (a1 + b1), 0.5 * (a2 + b2)


@register_jitable
def norm2x2(a: float, b: float, c: float, d: float) -> float:
    """Spectral norm of [[a, b], [c, d]] (largest singular value, closed form)."""
    t = a * a + b * b + c * c + d * d
    det = a * d - b * c
    return np.sqrt(0.5 * (t + np.sqrt(max(t * t - 4.0 * det * det, 0.0))))


def put(dst: np.ndarray, start: int, src: np.ndarray) -> None:
    """dst[start : start + len(src)] = src (numpy; compiled code gets :func:`_put_jit`'s loop)."""
    dst[start: start + src.shape[0]] = src


@overload(put, jit_options={"error_model": "numpy"})
def _put_jit(dst, start, src):
    # numba compiles an array slice assignment with its shape-mismatch error message, string
    # formatting included, which makes most of a kernel's first compilation when it has several;
    # the loop writes the same values
    def impl(dst, start, src):
        for i in range(src.shape[0]):
            dst[start + i] = src[i]

    return impl
