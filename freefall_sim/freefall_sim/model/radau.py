"""Radau IIA (order 5, three stages) for the rig's ODE, compiled: the stiff integrator of :class:`Simulation`.

The method is the one of Hairer & Wanner, *Solving ODEs II* (Section IV.8, code RADAU5), as scipy's ``Radau``
also implements it: the collocation system is solved by simplified Newton iterations, decoupled by the
eigen-decomposition of the Butcher matrix into one real and one complex linear system; those are factored
on the states some derivative reads only (the energy quadratures then follow by substitution, :func:`_solve`);
the error is estimated with the embedded third-order formula (filtered through the real system, once more on
a first or rejected step) and the step size chosen by the predictive (Gustafsson) controller. The Jacobian is
a forward difference evaluated in column groups that share no differenced row (:func:`column_groups`; entries
known to be constant are set, not differenced: :class:`JacobianStructure`), and is only
recomputed when Newton converges slowly or fails. Dense output is the collocation polynomial.

Everything per step runs in compiled code (:func:`radau_step`), and so do runs of steps up to a time or a
down-lock (:func:`radau_advance`); :class:`RadauSolver` holds the work arrays and offers what
:class:`Simulation` uses: ``t``, ``t_old``, ``y``, ``status`` and ``dense_output()`` as scipy's ``OdeSolver``
has them, and ``advance()`` instead of its ``step()``. The method's coefficients are derived below from the
collocation nodes, not typed in; tests compare whole runs with scipy's ``Radau`` on the same right-hand side.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from freefall_sim.model.jit import allocating_kernel, kernel
from freefall_sim.model.system import lock_reached, moving_gear_peaks, rig_rhs, rig_rhs_into


def _coefficients() -> tuple[np.ndarray, np.ndarray, np.ndarray, float, complex, np.ndarray, np.ndarray]:
    """Nodes, Butcher matrix transforms, eigenvalues, error weights and dense-output matrix of Radau IIA 5."""
    s6 = math.sqrt(6.0)
    nodes = np.array([(4.0 - s6) / 10.0, (4.0 + s6) / 10.0, 1.0])
    # Collocation: A[i, j] = integral over [0, c_i] of the j-th Lagrange polynomial on the nodes.
    vandermonde = np.array([[c**k for c in nodes] for k in range(3)])  # row k: c_j^k
    powers = np.array([[c ** (k + 1) / (k + 1) for k in range(3)] for c in nodes])  # integral of c^k to c_i
    butcher = powers @ np.linalg.inv(vandermonde.T)  # sum_j A_ij c_j^k = c_i^(k+1)/(k+1), k = 0..2
    inverse = np.linalg.inv(butcher)
    values, vectors = np.linalg.eig(inverse)
    real = int(np.argmin(np.abs(values.imag)))
    pair = int(np.argmax(values.imag))
    transform = np.column_stack([vectors[:, real].real, vectors[:, pair].real, vectors[:, pair].imag])
    inverse_transform = np.linalg.inv(transform)
    blocks = inverse_transform @ inverse @ transform  # diag(gamma, [[alpha, beta], [-beta, alpha]])
    gamma, alpha, beta = blocks[0, 0], blocks[1, 1], blocks[1, 2]
    expected = np.array([[gamma, 0, 0], [0, alpha, beta], [0, -beta, alpha]])
    assert np.allclose(blocks, expected, atol=1e-10), "Radau IIA transform is not block-diagonal"
    # Embedded order-3 formula y0 + h (f0 / gamma + sum b_hat_i f_i): its difference to the collocation
    # solution is h f0 / gamma + e . Z with e = A^-T (b_hat - b); weights in the form gamma * e.
    weights_hat = np.linalg.solve(np.vander(nodes, 3, increasing=True).T, np.array([1.0 - 1.0 / gamma, 0.5, 1.0 / 3.0]))
    error_weights = gamma * np.linalg.solve(butcher.T, weights_hat - butcher[2])
    # Dense output: Z_i = sum_k Q_k c_i^(k+1), so Q = V^-1 Z with V_ik = c_i^(k+1).
    dense = np.linalg.inv(np.array([[c ** (k + 1) for k in range(3)] for c in nodes]))
    return nodes, transform, inverse_transform, gamma, complex(alpha, -beta), error_weights, dense


NODES, T, TI, GAMMA, MU_COMPLEX, ERROR_WEIGHTS, DENSE = _coefficients()
NEWTON_MAXITER = 6
MIN_FACTOR, MAX_FACTOR = 0.2, 10.0
# Scalar work slots of a solver (one float array, so the compiled step keeps its state between calls).
(
    S_T,
    S_H,
    S_H_PREVIOUS,
    S_ERROR_PREVIOUS,
    S_T_OLD,
    S_H_LU,
    S_JAC_CURRENT,
    S_HAS_POLY,
    S_REJECTED,
    S_NEWTON_TOLERANCE,
) = range(10)
STATUS_OK, STATUS_STEP_TOO_SMALL = 0, 1
# A factorization of one of the Newton matrices: (lu, pivots, nonzeros) as lu_factor fills them, and a vector of
# the matrix's size and type that its solves work in (kernels create no arrays).
Factorization = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


@kernel
def _magnitude(x: complex) -> float:
    """|re| + |im| of ``x`` (|x| for a real one)."""
    return abs(x.real) + abs(x.imag)


@kernel
def lu_factor(a: np.ndarray, pivots: np.ndarray, nonzeros: np.ndarray) -> None:
    """LU decomposition with partial pivoting of the square matrix ``a`` (real or complex), in place.

    The pivot is the entry largest in |re| + |im| (as LAPACK chooses complex pivots: no hypot per entry). The
    diagonal keeps the *reciprocals* of U's diagonal, so that a solve multiplies (complex divisions are slow);
    a zero pivot leaves inf there, and a solve then gives a non-finite result (the step is rejected).

    The rig's matrices are sparse (a fifth of the entries of a 20 x 20 factor are nonzero): the elimination
    visits only the pivot row's nonzero columns, and ``nonzeros`` (int, 2 x n x (n + 1)) receives where each
    row's nonzero entries are, for :func:`lu_solve`: ``nonzeros[0, i]`` for L (left of the diagonal) and
    ``nonzeros[1, i]`` for U (right of it), each a count followed by that many columns in increasing order.
    Skipping only exact zeros, the arithmetic is that of the dense algorithm, term for term."""
    n = a.shape[0]
    for k in range(n):
        p, largest = k, _magnitude(a[k, k])
        for i in range(k + 1, n):
            size = _magnitude(a[i, k])
            if size > largest:
                p, largest = i, size
        pivots[k] = p
        if p != k:
            for j in range(n):
                a[k, j], a[p, j] = a[p, j], a[k, j]
        count = 0  # row k of U is final now: where it is nonzero is where the elimination below works
        for j in range(k + 1, n):
            if a[k, j] != 0:
                count += 1
                nonzeros[1, k, count] = j
        nonzeros[1, k, 0] = count
        if a[k, k] == 0:
            a[k, k] = math.inf  # singular: a solve gives a non-finite result
            continue
        inverse = 1.0 / a[k, k]
        a[k, k] = inverse
        for i in range(k + 1, n):
            if a[i, k] != 0:  # most rows have nothing to eliminate
                factor = a[i, k] * inverse
                a[i, k] = factor
                for e in range(1, count + 1):
                    j = nonzeros[1, k, e]
                    a[i, j] -= factor * a[k, j]
    for i in range(n):  # L is final only now: later pivoting swaps whole rows
        count = 0
        for j in range(i):
            if a[i, j] != 0:
                count += 1
                nonzeros[0, i, count] = j
        nonzeros[0, i, 0] = count


@kernel
def lu_solve(lu: np.ndarray, pivots: np.ndarray, nonzeros: np.ndarray, b: np.ndarray) -> None:
    """Solve ``lu x = b`` in place in ``b`` with the output of :func:`lu_factor` (reciprocal diagonal), visiting
    only the nonzero entries."""
    n = lu.shape[0]
    for k in range(n):
        p = pivots[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
    for i in range(n):
        for e in range(1, nonzeros[0, i, 0] + 1):
            j = nonzeros[0, i, e]
            b[i] -= lu[i, j] * b[j]
    for i in range(n - 1, -1, -1):
        for e in range(1, nonzeros[1, i, 0] + 1):
            j = nonzeros[1, i, e]
            b[i] -= lu[i, j] * b[j]
        b[i] *= lu[i, i]  # the reciprocal of U's diagonal entry


@kernel
def _rms(values: np.ndarray, scale: np.ndarray) -> float:
    total = 0.0
    for i in range(values.shape[0]):
        v = abs(values[i]) / scale[i]
        total += v * v
    return math.sqrt(total / values.shape[0])


@allocating_kernel
def finite_difference_jacobian(
    t: float,
    y: np.ndarray,
    f: np.ndarray,
    c: np.ndarray,
    jac: np.ndarray,
    group_of: np.ndarray,
    groups: int,
    pattern: np.ndarray,
    linear: np.ndarray,
    typical: np.ndarray,
) -> None:
    """Jacobian of rig_rhs into ``jac``: the constant entries ``linear``, and forward differences where
    ``pattern`` says derivative i reads state j nonlinearly, perturbing the columns of one group together.

    ``group_of[j]`` is column j's group (-1: no differenced entry). Steps are sqrt(eps) relative to the state,
    or to ``typical``."""
    n = y.shape[0]
    jac[:, :] = linear
    shifted = y.copy()
    steps = np.empty(n)
    diff = np.empty(n)
    for j in range(n):
        steps[j] = 1.5e-8 * max(abs(y[j]), typical[j])
    for group in range(groups):
        for j in range(n):
            shifted[j] = y[j] + steps[j] if group_of[j] == group else y[j]
        for j in range(n):
            if group_of[j] == group:
                steps[j] = shifted[j] - y[j]  # the step actually taken in floating point
        rig_rhs_into(t, shifted, c, diff)
        for j in range(n):
            if group_of[j] == group:
                for i in range(n):
                    if pattern[i, j]:
                        jac[i, j] = (diff[i] - f[i]) / steps[j]


@kernel
def _decompose(
    h: float,
    jac: np.ndarray,
    read: np.ndarray,
    real: Factorization,
    complex_: Factorization,
) -> None:
    """Factor gamma/h - J into ``real`` and mu/h - J into ``complex_`` (each a :data:`Factorization`) on the
    ``read`` states only (see :func:`_solve`)."""
    lu_real, lu_complex = real[0], complex_[0]
    m = read.shape[0]
    for i in range(m):
        for j in range(m):
            lu_real[i, j] = -jac[read[i], read[j]]
            lu_complex[i, j] = -jac[read[i], read[j]]
        lu_real[i, i] += GAMMA / h
        lu_complex[i, i] += MU_COMPLEX / h
    lu_factor(real[0], real[1], real[2])
    lu_factor(complex_[0], complex_[1], complex_[2])


@kernel
def _solve(
    factors: Factorization,
    inverse_shift: complex,
    jac: np.ndarray,
    read: np.ndarray,
    unread: np.ndarray,
    b: np.ndarray,
) -> None:
    """Solve (shift - J) x = b in place in ``b``, with ``factors`` the :data:`Factorization` of its ``read`` rows
    and columns and ``inverse_shift`` = 1 / shift.

    No derivative reads an ``unread`` state (an energy quadrature): its column of J is zero, so the read states
    solve on their own and each unread one follows by substitution, shift x_q - J_qr x_r = b_q, over the read
    states r its own derivative reads: row u of ``unread`` is (q, their number, their positions in ``read``)."""
    m = read.shape[0]
    x = factors[3]
    for i in range(m):
        x[i] = b[read[i]]
    lu_solve(factors[0], factors[1], factors[2], x)
    for i in range(m):
        b[read[i]] = x[i]
    for u in range(unread.shape[0]):
        q = unread[u, 0]
        total = b[q]
        for e in range(2, 2 + unread[u, 1]):
            i = unread[u, e]
            total += jac[q, read[i]] * x[i]
        b[q] = total * inverse_shift


@allocating_kernel
def _newton(
    t: float,
    y: np.ndarray,
    h: float,
    z: np.ndarray,
    scale: np.ndarray,
    c: np.ndarray,
    jac: np.ndarray,
    read: np.ndarray,
    unread: np.ndarray,
    real: Factorization,
    complex_: Factorization,
    tolerance: float,
) -> tuple[bool, int, float]:
    """Solve the collocation system for the stage increments ``z`` (3 x n, in place from its initial guess).

    Returns (converged, iterations, last convergence rate)."""
    n = y.shape[0]
    w = np.zeros((3, n))
    for k in range(3):
        for i in range(n):
            w[k, i] = TI[k, 0] * z[0, i] + TI[k, 1] * z[1, i] + TI[k, 2] * z[2, i]
    stage_f = np.empty((3, n))
    stage_y = np.empty(n)
    real_rhs = np.empty(n)
    complex_rhs = np.empty(n, dtype=np.complex128)
    dw = np.empty((3, n))
    norm_old = -1.0
    rate = -1.0
    for iteration in range(NEWTON_MAXITER):
        for k in range(3):
            for i in range(n):
                stage_y[i] = y[i] + z[k, i]
            rig_rhs_into(t + NODES[k] * h, stage_y, c, stage_f[k])
        for k in range(3):
            for i in range(n):
                if not math.isfinite(stage_f[k, i]):
                    return False, iteration + 1, rate
        for i in range(n):
            g0 = TI[0, 0] * stage_f[0, i] + TI[0, 1] * stage_f[1, i] + TI[0, 2] * stage_f[2, i]
            g1 = TI[1, 0] * stage_f[0, i] + TI[1, 1] * stage_f[1, i] + TI[1, 2] * stage_f[2, i]
            g2 = TI[2, 0] * stage_f[0, i] + TI[2, 1] * stage_f[1, i] + TI[2, 2] * stage_f[2, i]
            real_rhs[i] = g0 - GAMMA / h * w[0, i]
            complex_rhs[i] = complex(g1, g2) - MU_COMPLEX / h * complex(w[1, i], w[2, i])
        _solve(real, h / GAMMA, jac, read, unread, real_rhs)
        _solve(complex_, h / MU_COMPLEX, jac, read, unread, complex_rhs)
        for i in range(n):
            dw[0, i] = real_rhs[i]
            dw[1, i] = complex_rhs[i].real
            dw[2, i] = complex_rhs[i].imag
        total = 0.0
        for k in range(3):
            for i in range(n):
                v = dw[k, i] / scale[i]
                total += v * v
        norm = math.sqrt(total / (3 * n))
        if not math.isfinite(norm):
            return False, iteration + 1, rate
        if norm_old >= 0.0:
            rate = norm / norm_old
        if rate >= 1.0 or (rate > 0.0 and rate ** (NEWTON_MAXITER - iteration) / (1.0 - rate) * norm > tolerance):
            return False, iteration + 1, rate
        w += dw
        for k in range(3):
            for i in range(n):
                z[k, i] = T[k, 0] * w[0, i] + T[k, 1] * w[1, i] + T[k, 2] * w[2, i]
        if norm == 0.0 or (rate > 0.0 and rate / (1.0 - rate) * norm < tolerance):
            return True, iteration + 1, rate
        norm_old = norm
    return False, NEWTON_MAXITER, rate


@allocating_kernel
def radau_step(
    work: np.ndarray,
    y: np.ndarray,
    f: np.ndarray,
    y_old: np.ndarray,
    poly: np.ndarray,
    c: np.ndarray,
    rtol: float,
    atol: np.ndarray,
    jac: np.ndarray,
    read: np.ndarray,
    unread: np.ndarray,
    real: Factorization,
    complex_: Factorization,
    group_of: np.ndarray,
    groups: int,
    pattern: np.ndarray,
    linear: np.ndarray,
    typical: np.ndarray,
) -> int:
    """Take one accepted step from (work[S_T], y), rejecting and retrying as the error control needs.

    On success ``y_old``/``work[S_T_OLD]`` hold the step's start, ``y``/``f``/``work[S_T]`` its end and ``poly``
    (n x 3) its collocation polynomial; returns a STATUS_* code."""
    n = y.shape[0]
    t = work[S_T]
    h = work[S_H]
    z = np.zeros((3, n))
    scale = np.empty(n)
    while True:
        if h < 10.0 * 2.220446049250313e-16 * max(abs(t), 1.0):
            return STATUS_STEP_TOO_SMALL
        for i in range(n):
            scale[i] = atol[i] + abs(y[i]) * rtol
        if work[S_H_LU] != h:
            _decompose(h, jac, read, real, complex_)
            work[S_H_LU] = h
        # Initial guess: the previous step's collocation polynomial extrapolated over the new step.
        if work[S_HAS_POLY] != 0.0:
            ratio = h / work[S_H_PREVIOUS]
            for k in range(3):
                x = 1.0 + NODES[k] * ratio
                for i in range(n):
                    z[k, i] = poly[i, 0] * (x - 1.0) + poly[i, 1] * (x * x - 1.0) + poly[i, 2] * (x * x * x - 1.0)
        else:
            z[:, :] = 0.0
        converged, iterations, rate = _newton(
            t,
            y,
            h,
            z,
            scale,
            c,
            jac,
            read,
            unread,
            real,
            complex_,
            work[S_NEWTON_TOLERANCE],
        )
        if not converged:  # as RADAU5 does: halve the step, with a fresh Jacobian unless it already is
            if work[S_JAC_CURRENT] == 0.0:
                finite_difference_jacobian(t, y, f, c, jac, group_of, groups, pattern, linear, typical)
                work[S_JAC_CURRENT] = 1.0
            h *= 0.5
            work[S_REJECTED] = 1.0
            continue
        y_new = y + z[2]
        for i in range(n):
            scale[i] = atol[i] + max(abs(y[i]), abs(y_new[i])) * rtol
        error = np.empty(n)
        for i in range(n):
            error[i] = f[i] + (ERROR_WEIGHTS[0] * z[0, i] + ERROR_WEIGHTS[1] * z[1, i] + ERROR_WEIGHTS[2] * z[2, i]) / h
        correction = error.copy()
        _solve(real, h / GAMMA, jac, read, unread, error)
        if work[S_REJECTED] != 0.0 or work[S_HAS_POLY] == 0.0:  # first or rejected step: filter once more
            filtered = rig_rhs(t, y + error, c)
            for i in range(n):
                error[i] = filtered[i] + correction[i] - f[i]
            _solve(real, h / GAMMA, jac, read, unread, error)
        error_norm = _rms(error, scale)
        safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + iterations)
        if error_norm > 1.0:
            h *= max(MIN_FACTOR, safety * error_norm**-0.25)
            work[S_REJECTED] = 1.0
            continue
        # Accepted.
        if error_norm == 0.0:
            factor = MAX_FACTOR
        else:
            factor = safety * error_norm**-0.25
            if work[S_ERROR_PREVIOUS] > 0.0 and work[S_HAS_POLY] != 0.0:
                predictive = (h / work[S_H_PREVIOUS]) * (work[S_ERROR_PREVIOUS] / error_norm) ** 0.25
                factor *= min(1.0, predictive)
            factor = min(MAX_FACTOR, factor)
        if work[S_REJECTED] != 0.0:
            factor = min(1.0, factor)
        y_old[:] = y
        work[S_T_OLD] = t
        for i in range(n):
            for k in range(3):
                poly[i, k] = DENSE[k, 0] * z[0, i] + DENSE[k, 1] * z[1, i] + DENSE[k, 2] * z[2, i]
        y[:] = y_new
        work[S_T] = t + h
        rig_rhs_into(t + h, y, c, f)
        work[S_H_PREVIOUS] = h
        work[S_ERROR_PREVIOUS] = error_norm
        work[S_HAS_POLY] = 1.0
        work[S_REJECTED] = 0.0
        # Keep the step (and the decompositions) when the controller would change it by little.
        work[S_H] = h if 1.0 <= factor < 1.2 else h * factor
        if iterations > 2 and rate > 1e-3:  # Newton slowed down: the Jacobian is stale
            finite_difference_jacobian(work[S_T], y, f, c, jac, group_of, groups, pattern, linear, typical)
            work[S_H_LU] = 0.0
            work[S_JAC_CURRENT] = 1.0
        else:
            work[S_JAC_CURRENT] = 0.0
        return STATUS_OK


@kernel
def dense_value_into(t: float, t_old: float, h: float, y_old: np.ndarray, poly: np.ndarray, out: np.ndarray) -> None:
    """The collocation polynomial of the last step at ``t``, written into ``out``."""
    x = (t - t_old) / h
    for i in range(y_old.shape[0]):
        out[i] = y_old[i] + poly[i, 0] * x + poly[i, 1] * x * x + poly[i, 2] * x * x * x


@allocating_kernel
def dense_value(t: float, t_old: float, h: float, y_old: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """The collocation polynomial of the last step at ``t``."""
    out = np.empty_like(y_old)
    dense_value_into(t, t_old, h, y_old, poly, out)
    return out


@kernel
def dense_peaks(
    t_end: float,
    t_old: float,
    h: float,
    y_old: np.ndarray,
    poly: np.ndarray,
    samples: int,
    c: np.ndarray,
    peaks: np.ndarray,
    point: np.ndarray,
) -> None:
    """:func:`moving_gear_peaks` at ``samples + 1`` points of the last step's polynomial on [t_old, t_end]
    (``point``: a state vector to work in)."""
    for k in range(samples + 1):
        dense_value_into(t_old + (t_end - t_old) * k / samples, t_old, h, y_old, poly, point)
        moving_gear_peaks(point, c, peaks)


@allocating_kernel
def radau_advance(
    t_end: float,
    samples: int,
    peaks: np.ndarray,
    work: np.ndarray,
    y: np.ndarray,
    f: np.ndarray,
    y_old: np.ndarray,
    poly: np.ndarray,
    c: np.ndarray,
    rtol: float,
    atol: np.ndarray,
    jac: np.ndarray,
    read: np.ndarray,
    unread: np.ndarray,
    real: Factorization,
    complex_: Factorization,
    group_of: np.ndarray,
    groups: int,
    pattern: np.ndarray,
    linear: np.ndarray,
    typical: np.ndarray,
) -> tuple[int, int, bool]:
    """Take steps (:func:`radau_step`) until one ends at or after ``t_end`` or ends with a gear in transit at or
    past its down-lock; raise ``peaks`` over each step that does not (:func:`dense_peaks`, ``samples``).

    Returns (STATUS_* code, steps taken, whether the last step reached a down-lock); the last step's start,
    end and polynomial are left as :func:`radau_step` leaves them."""
    steps = 0
    point = np.empty(y.shape[0])  # the polynomial's value where the lock and the peaks are looked at
    while True:
        status = radau_step(
            work, y, f, y_old, poly, c, rtol, atol, jac, read, unread, real, complex_, group_of, groups, pattern,
            linear, typical,
        )  # fmt: skip
        if status != STATUS_OK:
            return status, steps, False
        steps += 1
        dense_value_into(work[S_T], work[S_T_OLD], work[S_H_PREVIOUS], y_old, poly, point)
        if lock_reached(point, c):
            return STATUS_OK, steps, True
        dense_peaks(work[S_T], work[S_T_OLD], work[S_H_PREVIOUS], y_old, poly, samples, c, peaks, point)
        if work[S_T] >= t_end:
            return STATUS_OK, steps, False


@allocating_kernel
def initial_step(t: float, y: np.ndarray, f: np.ndarray, c: np.ndarray, rtol: float, atol: np.ndarray) -> float:
    """Starting step size (s) from the sizes of y, f and a second derivative (Hairer, Norsett & Wanner I,
    Section II.4), for a method whose error estimate is of order 3."""
    scale = atol + np.abs(y) * rtol
    d0, d1 = _rms(y, scale), _rms(f, scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    f1 = rig_rhs(t + h0, y + h0 * f, c)
    d2 = _rms(f1 - f, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** 0.25
    return min(100.0 * h0, h1)


def column_groups(differenced: np.ndarray, reads: np.ndarray) -> np.ndarray:
    """Each column's group (-1: no differenced entry), from a greedy partition of the columns into groups, so
    that one evaluation perturbs a whole group: a column joins a group when no row it is differenced in reads
    a column of the group, and it reads no row a column of the group is differenced in (``reads``: the
    differenced entries and the constant ones)."""
    group_of = np.full(differenced.shape[1], -1, dtype=np.int64)
    members: list[tuple[np.ndarray, np.ndarray]] = []  # per group: rows differenced, rows read
    for col in np.flatnonzero(differenced.any(axis=0)):
        own_differenced, own_reads = differenced[:, col], reads[:, col]
        for number, (rows_differenced, rows_read) in enumerate(members):
            if not ((rows_read & own_differenced).any() or (rows_differenced & own_reads).any()):
                rows_differenced |= own_differenced
                rows_read |= own_reads
                group_of[col] = number
                break
        else:
            group_of[col] = len(members)
            members.append((own_differenced.copy(), own_reads.copy()))
    return group_of


class JacobianStructure:
    """Where a right-hand side's Jacobian is nonzero and how it is formed (rows: derivatives, columns: states).

    ``differenced`` (bool) marks the entries found by forward differences; ``linear`` holds the entries that are
    constants, zero elsewhere (none of them differenced). Derived once: ``group_of``, the :func:`column_groups`
    of the differenced entries (``groups`` of them); ``read``, the states some derivative reads, on which the
    linear algebra runs; ``unread``, how each other state follows by substitution (see :func:`_solve`)."""

    def __init__(self, differenced: np.ndarray, linear: np.ndarray) -> None:
        if (differenced & (linear != 0.0)).any():
            raise ValueError("an entry of the Jacobian is both differenced and constant")
        self.differenced = differenced
        self.linear = linear
        reads = differenced | (linear != 0.0)
        self.group_of = column_groups(differenced, reads)
        self.groups = int(self.group_of.max()) + 1
        self.read = np.flatnonzero(reads.any(axis=0))
        unread = np.flatnonzero(~reads.any(axis=0))
        self.unread = np.zeros((unread.size, self.read.size + 2), np.int64)  # row u: (q, count, positions)
        for u, q in enumerate(unread):
            positions = np.flatnonzero(reads[q, self.read])
            self.unread[u, : 2 + positions.size] = (q, positions.size, *positions)


@allocating_kernel
def grouped_jacobian(
    t: float,
    y: np.ndarray,
    c: np.ndarray,
    group_of: np.ndarray,
    groups: int,
    pattern: np.ndarray,
    linear: np.ndarray,
    typical: np.ndarray,
) -> np.ndarray:
    """The Jacobian of rig_rhs at (t, y), as :func:`finite_difference_jacobian` computes it (for scipy's
    solvers)."""
    n = y.shape[0]
    jac = np.zeros((n, n))
    finite_difference_jacobian(t, y, rig_rhs(t, y, c), c, jac, group_of, groups, pattern, linear, typical)
    return jac


class RadauSolver:
    """Compiled Radau IIA from (t0, y0) with no end time, for the constants ``c`` (FreefallSystem.pack).

    ``structure`` says where rig_rhs's Jacobian is nonzero and how it is formed, ``typical`` the magnitude of
    each state for finite-difference steps near zero."""

    def __init__(
        self,
        c: np.ndarray,
        t0: float,
        y0: np.ndarray,
        rtol: float,
        atol: np.ndarray,
        structure: JacobianStructure,
        typical: np.ndarray,
    ) -> None:
        n = y0.size
        self.c = c
        self.rtol = rtol
        self.atol = np.asarray(atol, dtype=float)
        self.pattern = structure.differenced
        self.linear = structure.linear
        self.typical = typical
        self.group_of = structure.group_of
        self.groups = structure.groups
        self.y = np.array(y0, dtype=float)
        self.f = rig_rhs(t0, self.y, c)
        self.y_old = self.y.copy()
        self.poly = np.zeros((n, 3))
        self._point = np.empty(n)  # where peaks() evaluates the polynomial (once a tick: no array a call)
        self.jac = np.zeros((n, n))
        self.read, self.unread = structure.read, structure.unread
        m = self.read.size  # the linear algebra runs on the states some derivative reads
        self.real, self.complex = (
            (np.zeros((m, m), dtype), np.zeros(m, np.int64), np.zeros((2, m, m + 1), np.int64), np.zeros(m, dtype))
            for dtype in (np.float64, np.complex128)
        )
        self.work = np.zeros(S_NEWTON_TOLERANCE + 1)
        self.work[S_T] = self.work[S_T_OLD] = t0
        self.work[S_H] = initial_step(t0, self.y, self.f, c, rtol, self.atol)
        self.work[S_NEWTON_TOLERANCE] = max(10 * np.finfo(float).eps / rtol, min(0.03, rtol**0.5))
        finite_difference_jacobian(
            t0, self.y, self.f, c, self.jac, self.group_of, self.groups, self.pattern, self.linear, typical
        )
        self.work[S_JAC_CURRENT] = 1.0
        self.status = "running"

    @property
    def t(self) -> float:
        """Time (s) of the solver's state."""
        return float(self.work[S_T])

    @property
    def t_old(self) -> float:
        """Time (s) of the last step's start."""
        return float(self.work[S_T_OLD])

    def advance(self, t_end: float, samples: int, peaks: np.ndarray) -> tuple[int, bool, str | None]:
        """Step until a step ends at or after ``t_end`` (s) or reaches a down-lock, raising ``peaks`` over the
        steps that do not (:func:`radau_advance`). Returns (steps taken, whether the last step reached a
        down-lock, a message when stepping failed: then ``status`` is "failed")."""
        code, steps, reached = radau_advance(
            t_end, samples, peaks, self.work, self.y, self.f, self.y_old, self.poly, self.c, self.rtol, self.atol,
            self.jac, self.read, self.unread, self.real, self.complex, self.group_of, self.groups, self.pattern,
            self.linear, self.typical,
        )  # fmt: skip
        if code == STATUS_OK:
            return steps, reached, None
        self.status = "failed"
        message = "required step size is less than spacing between numbers (Newton fails or the error stays large)"
        return steps, False, message

    def peaks(self, t_end: float, samples: int, c: np.ndarray, peaks: np.ndarray) -> None:
        """Raise ``peaks`` (see :func:`moving_gear_peaks`) over the last step's polynomial up to ``t_end``."""
        t_old, h = float(self.work[S_T_OLD]), float(self.work[S_H_PREVIOUS])
        dense_peaks(t_end, t_old, h, self.y_old, self.poly, samples, c, peaks, self._point)

    def dense_output(self) -> Callable[[float], np.ndarray]:
        """The last step's interpolant, y(t) for t in [t_old, t]."""
        t_old, h = float(self.work[S_T_OLD]), float(self.work[S_H_PREVIOUS])
        y_old, poly = self.y_old.copy(), self.poly.copy()
        return lambda t: dense_value(t, t_old, h, y_old, poly)
