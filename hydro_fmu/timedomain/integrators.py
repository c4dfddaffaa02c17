"""Exact steps of the linear time-domain system X' = A X + B f: the first-order-hold
discretisation and its form in modal coordinates; classical RK4 sub-steps for the nonlinear
cases (end stops, exact hydrostatics).

With the forcing f taken linear over a step of length h (first-order hold), the step is exact:
X(t + h) = Phi X(t) + G0 f(t) + G1 f(t + h), from the matrix exponential of an augmented matrix
(:func:`first_order_hold`). In the coordinates of :class:`ModalBasis` the same step costs O(n)
per step instead of a dense n x n product (:class:`ModalStep`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.linalg.lapack
from numpy.typing import NDArray

from hexsim_common.logs import get_logger
from hydro_fmu.timedomain import kinematics as kin
from hydro_fmu.timedomain.waves import content_serial

Array = NDArray[np.float64]
N = kin.N_Q
log = get_logger("hydro.integrators")


StaticsChain = tuple[Array, float, Array]  # (q, sub-step, hydrostatic residual) at a start


def rk4_substeps(
    rate: Callable[[Array, Array, Array | None], Array],
    X: Array,
    f0: Array,
    f1: Array,
    h: float,
    m: int,
    statics: Callable[[Array], Array] | None = None,
    iq: slice | NDArray[np.intp] | None = None,
    chain: StaticsChain | None = None,
) -> tuple[Array, StaticsChain | None]:
    """X after m classical RK4 sub-steps of h / m of X' = rate(X, f, s), the forcing f linear in
    time from f0 to f1; returns (X, chain).

    ``statics(q)`` (optional; q = X[iq]): the exact hydrostatic residual d = Q(q) - (Q0 - C q),
    evaluated once per sub-step at its start and continued over the stages linearly in time from
    the previous sub-step's start (``chain``, its (q, sub-step, d); when this sub-step follows
    it), else held: Q(q) ~ Q(q_k) - C (q - q_k) + d' (t - t_k). Without it ``rate`` gets s =
    None (no residual, or the rate evaluates it itself at every stage)."""
    hs = h / m
    for k in range(m):
        a, b = k / m, (k + 1) / m
        fa, fb = (1 - a) * f0 + a * f1, (1 - b) * f0 + b * f1
        fm = 0.5 * (fa + fb)
        s1 = s2 = s4 = None
        if statics is not None:
            s1 = s2 = s4 = statics(X[iq])
            if chain is not None and chain[1] == hs and np.array_equal(chain[0], X[iq]):
                dd = s1 - chain[2]
                s2, s4 = s1 + 0.5 * dd, s1 + dd
        k1 = rate(X, fa, s1)
        k2 = rate(X + 0.5 * hs * k1, fm, s2)
        k3 = rate(X + 0.5 * hs * k2, fm, s2)
        k4 = rate(X + hs * k3, fb, s4)
        X = X + hs / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        if statics is not None:
            chain = (X[iq].copy(), hs, s1)
    return X, chain


def first_order_hold(A: Array, B: Array, h: float) -> Array:
    """[Phi | G0 | G1] (contiguous) of the exact step of length h of X' = A X + B f with f
    linear over the step: X(t + h) = Phi X(t) + G0 f(t) + G1 f(t + h)."""
    nx, nf = A.shape[0], B.shape[1]
    aug = np.zeros((nx + 2 * nf, nx + 2 * nf))
    aug[:nx, :nx] = A * h
    aug[:nx, nx : nx + nf] = B * h
    aug[nx : nx + nf, nx + nf :] = np.eye(nf)
    e = scipy.linalg.expm(aug)
    phi, ga, gb = e[:nx, :nx], e[:nx, nx : nx + nf], e[:nx, nx + nf :]
    return np.ascontiguousarray(np.hstack([phi, ga - gb, gb]))


@dataclass
class ModalBasis:
    """Coordinates s in which the linear system X' = A X is block-diagonal: a small real block
    of the (near-)zero eigenvalues (rigid-body drift and integrators, whose Jordan structure has
    no eigenvector basis) and the other eigenvalues, diagonal, one of each complex-conjugate pair
    (real and imaginary parts interleaved in s). X = rec s, s = proj X.

    From the ordered real Schur form A = Z T Z^T, a Sylvester equation decoupling its two blocks
    and the eigenvectors of the large one; None (see :func:`modal_basis`) if that fails."""

    ns: int  # size of the small (slow) block
    lam: NDArray[np.complex128]  # (m,) eigenvalues kept in the diagonal block
    t11: Array  # (ns, ns) the slow block of A
    rec: Array  # (nx, ns + 2 m)
    proj: Array  # (ns + 2 m, nx)
    serial: str = ""  # tells a state's basis (content_serial of rec and proj)


def modal_basis(A: Array, slow: float = 1e-6) -> ModalBasis | None:
    """The :class:`ModalBasis` of A, eigenvalues |lambda| < ``slow`` in the small block."""
    try:
        T, Z, ns = scipy.linalg.schur(A, output="real", sort=lambda x, y: np.hypot(x, y) < slow)
        if ns == A.shape[0]:
            return None
        t11, t12, t22 = T[:ns, :ns], T[:ns, ns:], T[ns:, ns:]
        Y = np.zeros((0, A.shape[0]))
        if ns:
            y, scale, info = scipy.linalg.lapack.dtrsyl(t11, t22, -t12, isgn=-1)
            if info < 0 or not scale > 0:
                return None
            Y = y / scale  # t11 Y - Y t22 = -t12: [[I, Y], [0, I]] decouples the blocks
        lam, V = np.linalg.eig(t22)
        Vinv = np.linalg.inv(V)
    except (np.linalg.LinAlgError, ValueError):
        return None
    pos, real = lam.imag > 0, lam.imag == 0
    if np.count_nonzero(lam.imag < 0) != np.count_nonzero(pos):
        return None
    keep = pos | real
    c = np.where(pos[keep], 2.0, 1.0)  # a pair's two conjugate terms: 2 Re
    Z1, Z2 = Z[:, :ns], Z[:, ns:]
    wb = (Z1 @ Y + Z2) @ V[:, keep]  # (nx, m) right eigenvectors
    qb = Vinv[keep] @ Z2.T  # (m, nx) left
    m = wb.shape[1]
    rec = np.empty((A.shape[0], ns + 2 * m))
    rec[:, :ns] = Z1
    rec[:, ns::2] = c * wb.real
    rec[:, ns + 1 :: 2] = -c * wb.imag
    proj = np.empty((ns + 2 * m, A.shape[0]))
    proj[:ns] = Z1.T - Y @ Z2.T
    proj[ns::2] = qb.real
    proj[ns + 1 :: 2] = qb.imag
    return ModalBasis(ns, lam[keep], t11, rec, proj, content_serial(rec, proj))


@dataclass
class ModalStep:
    """The exact step [Phi | G0 | G1] of :meth:`HydroDynamics._discrete` in a
    :class:`ModalBasis`: [s(t + h); f1] = m [s_slow; f0; f1] + [0; mu * s_diag; 0] (s_diag
    complex, interleaved; f1, the force at t + h, copied through), and from that the outputs
    ``out`` @ [s; f1] = (X[:2N+3], the acceleration A[u] X + M^-1 f1)."""

    basis: ModalBasis
    m: Array  # (n_s + N, ns + nf2)
    mu: NDArray[np.complex128]  # (mm,)
    out: Array  # (2 N + 3 + N, n_s + N)
    n_s: int  # ns + 2 mm, the size of s


def modal_step(
    basis: ModalBasis,
    P: Array,
    h: float,
    a_u: Array,
    minv: Array,
    tol: float = 1e-10,
    extra: tuple[Array, Array] | None = None,
) -> ModalStep | None:
    """The :class:`ModalStep` of P = [Phi | G0 | G1] (step h), or None if it does not
    reproduce P to ``tol`` (relative: Phi on random states, each column of G0, G1).
    ``extra`` (r_x, r_f): more outputs r_x X + r_f f1 after the acceleration (held flaps'
    reaction torques)."""
    b, nx = basis, P.shape[0]
    ns, mm = b.ns, b.lam.size
    phi, g = P[:, :nx], P[:, nx:]
    mu = np.exp(b.lam * h)
    m = np.zeros((ns + 2 * mm, ns + g.shape[1]))
    # the slow block's own exponential (its drift integrators exact, not through the basis)
    if ns:
        m[:ns, :ns] = scipy.linalg.expm(b.t11 * h)
    m[:, ns:] = b.proj @ g
    # check against P: Phi on random states, and each forcing column
    x = np.random.default_rng(0).standard_normal((nx, 8))
    sx = b.proj @ x
    y = np.empty_like(sx)
    y[:ns] = m[:ns, :ns] @ sx[:ns]
    zr, zi, c, d = sx[ns::2], sx[ns + 1 :: 2], mu.real[:, None], mu.imag[:, None]
    y[ns::2], y[ns + 1 :: 2] = c * zr - d * zi, d * zr + c * zi
    px = phi @ x
    err = np.abs(b.rec @ y - px).max() / np.abs(px).max()
    gm, gmax = b.rec @ m[:, ns:], np.abs(g).max(axis=0)
    used = gmax > 0
    err = max(err, float(np.max(np.abs(gm - g).max(axis=0)[used] / gmax[used], initial=0.0)))
    if not err <= tol:
        log.info("modal step rejected (error %.3g): dense step kept", err)
        return None
    n_s, nf = ns + 2 * mm, N + 3
    m_ext = np.zeros((n_s + N, m.shape[1]))
    m_ext[:n_s] = m
    m_ext[n_s + np.arange(N), ns + nf + np.arange(N)] = 1.0  # f1 through
    ne = 0 if extra is None else extra[0].shape[0]
    out = np.zeros((3 * N + 3 + ne, n_s + N))
    out[: 2 * N + 3, :n_s] = b.rec[: 2 * N + 3]
    out[2 * N + 3 : 3 * N + 3, :n_s] = a_u @ b.rec
    out[2 * N + 3 : 3 * N + 3, n_s:] = minv
    if extra is not None:
        out[3 * N + 3 :, :n_s] = extra[0] @ b.rec
        out[3 * N + 3 :, n_s:] = extra[1]
    return ModalStep(b, m_ext, mu, out, n_s)
