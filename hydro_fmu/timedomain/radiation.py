"""Radiation memory: impulse responses, their state-space fit, and the convolution fallback.

Capytaine's convention exp(-i w t): the radiation force is F_r = -A_inf du/dt - int_0^t K(t - s)
u(s) ds, with K(t) = (2/pi) int_0^inf B(w) cos(w t) dw, and its transfer function

    K^(w) = int_0^inf K(t) exp(i w t) dt = B(w) - i w (A(w) - A_inf).

The pairs (i, j) of the reduced (9-DOF) K(t) that matter (by the peak of their normalised
transfer function) are realised as state-space systems K_ij(t) = c_i e^{A_j t} b_j, one
common-pole system per velocity u_j, by vector fitting their transfer functions on the BEM
frequencies (which matches B(w) and A(w) - A_inf directly, whatever the truncation ringing of a
tabulated K(t)), with B(0) = 0 imposed; the order is raised until the target R^2 is reached,
then the residues are refitted with weights toward the wave band (``RESIDUE_BANDS``).
Passivity (Re K^(w) positive semi-definite) is then enforced by a least-change perturbation of
the residues, and the dynamics checks that the coupled system is stable. The fit is reported as
R^2 of K(t) and of B(w) and A(w) - A_inf rebuilt from it against the BEM values; if a pair stays
poor, the memory is convolved directly instead, with a kernel matched to B(w) and A(w) - A_inf
at the database frequencies at the time step used (``matched_kernel``); its prior is the passive
state-space fit's K(t) when that fit is good (between the database frequencies the match is then
as passive as the fit), else K(t) of B(w). (``era_fit``, Kung's
Hankel-SVD realisation of a sampled K(t), is kept as a time-domain alternative.) All systems are
stacked into one block-diagonal
(A_r, B_r, C_r): x_r' = A_r x_r + B_r u, F_r,mem = C_r x_r.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


IRF_DEFINITION = "K(t) = (2/pi) int_0^wmax B cos(wt) dw, trapezoid, B(0) = 0"
IRF_TIME = np.arange(0.0, 60.0 + 0.025, 0.05)  # s: K(t) of a database read without one


def irf_from_damping(omega: Array, damping: Array, t: Array) -> Array:
    """K(t) = (2/pi) int_0^omega_max B(w) cos(w t) dw (trapezoidal rule, B taken to fall linearly
    to 0 at w = 0; truncated at the last frequency). ``damping`` has frequency first: (nw, ...);
    returns (nt, ...)."""
    w = np.r_[0.0, np.asarray(omega, dtype=float)]
    damping = np.asarray(damping, dtype=float)
    b = np.concatenate([np.zeros((1,) + damping.shape[1:]), damping], axis=0)
    wt = np.zeros_like(w)
    dw = np.diff(w)
    wt[:-1] += dw / 2
    wt[1:] += dw / 2
    kern = np.cos(np.outer(t, w)) * wt  # (nt, nw)
    return (2 / np.pi) * np.tensordot(kern, b, axes=(1, 0))


def r2(y: Array, yfit: Array) -> float:
    """Coefficient of determination of a fit."""
    ss = float(np.sum((y - np.mean(y)) ** 2))
    if ss == 0.0:
        return 1.0 if np.allclose(y, yfit) else 0.0
    return 1.0 - float(np.sum((y - yfit) ** 2)) / ss


def era_fit(k: Array, dt: float, order: int) -> tuple[Array, Array, Array] | None:
    """Continuous (A, b, c) with c e^{A t} b ~ k(t_m), t_m = m dt, by Kung's Hankel SVD.

    Returns None if the realisation is unstable or has no continuous logarithm.
    """
    n = (len(k) - 1) // 2
    idx = np.arange(n)[:, None] + np.arange(n)[None, :]
    h0, h1 = k[idx], k[idx + 1]
    u, s, vt = np.linalg.svd(h0)
    if order > len(s) or s[order - 1] <= 1e-14 * s[0]:
        return None
    sq = np.sqrt(s[:order])
    un, vn = u[:, :order] / sq, vt[:order].T / sq
    ad = un.T @ h1 @ vn
    b = sq * vt[:order, 0]
    c = sq * u[0, :order]
    lam, vec = np.linalg.eig(ad)
    if np.any(np.abs(lam) >= 1.0) or np.any((np.abs(lam.imag) < 1e-12) & (lam.real <= 0)):
        return None
    a = (vec @ np.diag(np.log(lam) / dt) @ np.linalg.inv(vec)).real
    return a, b, c


def ss_irf(a: Array, b: Array, c: Array, t: Array) -> Array:
    """c e^{A t} b on a time grid."""
    lam, vec = np.linalg.eig(a)
    cv = c @ vec
    vb = np.linalg.solve(vec, b)
    return (np.exp(np.outer(t, lam)) @ (cv * vb)).real


def ss_irf_mimo(a: Array, b: Array, c: Array, t: Array) -> Array:
    """K(t) = C e^{A t} B on a time grid, (nt, n_out, n_in)."""
    lam, vec = np.linalg.eig(a)
    cv = c @ vec
    vb = np.linalg.solve(vec, b)
    return np.einsum("ik,tk,kj->tij", cv, np.exp(np.outer(t, lam)), vb).real


def ss_transfer(a: Array, b: Array, c: Array, omega: Array) -> Array:
    """K^(w) = -c (A + i w I)^-1 b (complex, per w)."""
    lam, vec = np.linalg.eig(a)
    cv = c @ vec
    vb = np.linalg.solve(vec, b)
    return -((cv * vb)[None, :] / (lam[None, :] + 1j * omega[:, None])).sum(axis=1)


def _is_real(p: complex) -> bool:
    return abs(p.imag) <= 1e-9 * max(abs(p), 1e-300)


def _basis(s: NDArray[np.complex128], poles: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Real-coefficient partial-fraction basis at s: one column per real pole, two per pair."""
    cols = []
    for p in poles:
        if _is_real(p):
            cols.append(1.0 / (s - p.real))
        else:
            a, b = 1.0 / (s - p), 1.0 / (s - np.conj(p))
            cols += [a + b, 1j * a - 1j * b]
    return np.array(cols).T


def _relocate(ap: Array, bp: Array, ct: Array) -> NDArray[np.complex128]:
    """New poles: zeros of sigma, unstable ones flipped; one entry per real pole or pair."""
    z = np.linalg.eigvals(ap - np.outer(bp, ct))
    z = np.where(z.real > 0, -np.conj(z), z)
    out = [complex(x.real, 0.0) for x in z if _is_real(x)]
    out += [x for x in z if not _is_real(x) and x.imag > 0]
    return np.array(out)


def vector_fit(
    omega: Array, h: NDArray[np.complex128], n_pairs: int, n_iter: int = 12
) -> tuple[Array, Array, Array]:
    """Strictly proper rational fit H(s) = sum r/(s - p) (conjugate pairs) of H(i w) data.

    Vector fitting (Gustavsen & Semlyen 1999) with pole relocation and stable-pole flipping.
    Returns the real state-space (A, b, c) with H(s) = c (s I - A)^-1 b.
    """
    s = 1j * np.asarray(omega, dtype=float)
    beta = np.linspace(omega[0], omega[-1], n_pairs + 2)[1:-1] if n_pairs > 1 else [omega.mean()]
    poles = np.array([-b / 100 + 1j * b for b in beta])
    for _ in range(n_iter):
        phi = _basis(s, poles)
        lhs = np.hstack([phi, -h[:, None] * phi])
        m = np.vstack([lhs.real, lhs.imag])
        rhs = np.r_[h.real, h.imag]
        sol = np.linalg.lstsq(m, rhs, rcond=None)[0]
        ct = sol[phi.shape[1] :]
        # zeros of sigma(s) = 1 + sum ct phi: eig(Ap - bp ct^T) in the real realisation
        poles = _relocate(*_real_poles(poles), ct)
    phi = _basis(s, poles)
    sol = np.linalg.lstsq(np.vstack([phi.real, phi.imag]), np.r_[h.real, h.imag], rcond=None)[0]
    a, b = _real_poles(poles)
    return a, b, sol


def _real_poles(poles: NDArray[np.complex128]) -> tuple[Array, Array]:
    """Real block-diagonal realisation (A, b) matching the basis of :func:`_basis`."""
    n = sum(1 if _is_real(p) else 2 for p in poles)
    a, b = np.zeros((n, n)), np.zeros(n)
    i = 0
    for p in poles:
        if _is_real(p):
            a[i, i] = p.real
            b[i] = 1.0
            i += 1
        else:
            a[i : i + 2, i : i + 2] = [[p.real, p.imag], [-p.imag, p.real]]
            b[i] = 2.0
            i += 2
    return a, b


@dataclass
class PairFit:
    i: int
    j: int
    method: str  # "ss" or "conv"
    order: int
    r2_k: float
    r2_b: float
    r2_a: float


def _convolved_fits(fits: list[PairFit]) -> list[PairFit]:
    """The same pairs (their fit figures kept) marked convolved."""
    return [dataclasses.replace(f, method="conv") for f in fits]


@dataclass
class RadiationModel:
    """The radiation memory of the reduced system: state space plus optional convolution."""

    a: Array  # (nr, nr)
    b: Array  # (nr, n)
    c: Array  # (n, nr)
    conv_kernel: Array  # (nt, n, n) K(t) of the pairs convolved (zeros elsewhere)
    conv_time: Array  # (nt,)
    fits: list[PairFit] = field(default_factory=list)
    passive: bool = True  # Re H(i w) positive semi-definite on the check grid
    # BEM data the convolution kernel is matched to (see matched_kernel); None: K(t) as given
    conv_data: tuple[Array, Array, Array, Array] | None = None  # (omega, B, A, A_inf)
    # (A, B, C) of the passive state-space fit: the convolution kernel's prior (None: K(t) of B)
    prior: tuple[Array, Array, Array] | None = None

    @classmethod
    def convolution_only(
        cls,
        t: Array,
        irf: Array,
        fits: list[PairFit],
        conv_data: tuple[Array, Array, Array, Array] | None = None,
        passive: bool = True,
        prior: tuple[Array, Array, Array] | None = None,
    ) -> RadiationModel:
        """The whole memory convolved (no states): K(t) (nt, n, n) on ``t`` as tabulated, or
        the kernel matched to ``conv_data`` (omega, B, A, A_inf) at the step used, from the
        state-space ``prior`` (A, B, C) if given."""
        n = irf.shape[1]
        return cls(
            np.zeros((0, 0)),
            np.zeros((0, n)),
            np.zeros((n, 0)),
            irf.copy(),
            t,
            fits,
            passive,
            conv_data=conv_data,
            prior=prior,
        )

    @property
    def n_states(self) -> int:
        return self.a.shape[0]

    def convolved(
        self, t: Array, irf: Array, conv_data: tuple[Array, Array, Array, Array]
    ) -> RadiationModel | None:
        """This state-space fit as the prior of the whole memory convolved (what
        ``fit_radiation(force_convolution=True)`` makes from the same fit), or None if it is not
        a passive fit of every pair (then the convolution must be fitted afresh)."""
        if not (self.passive and self.n_states and all(f.method == "ss" for f in self.fits)):
            return None
        fits = _convolved_fits(self.fits)
        prior = (self.a, self.b, self.c)
        return RadiationModel.convolution_only(t, irf, fits, conv_data, self.passive, prior)

    @property
    def has_convolution(self) -> bool:
        return any(f.method == "conv" for f in self.fits)

    def convolution(self, dt: float) -> Convolution | None:
        """The direct convolution of the pairs marked "conv" at step dt (None if none): the
        kernel matched to the BEM data at that step if it is known, else K(t) as tabulated."""
        if not self.has_convolution:
            return None
        if self.conv_data is None:
            return Convolution(self.conv_time, self.conv_kernel, dt)
        prior = None if self.prior is None else functools.partial(ss_irf_mimo, *self.prior)
        taps, g = matched_kernel(*self.conv_data, dt, prior=prior)
        return Convolution(None, g, dt, taps=taps)

    def save(self, path, key: str = "") -> None:
        """Write the fitted model (and ``key``, e.g. the database's hash) to an .npz file."""
        fits = np.array(
            [(f.i, f.j, f.order, f.r2_k, f.r2_b, f.r2_a, f.method == "ss") for f in self.fits],
            dtype=float,
        ).reshape(-1, 7)
        np.savez(
            path,
            a=self.a,
            b=self.b,
            c=self.c,
            conv_kernel=self.conv_kernel,
            conv_time=self.conv_time,
            fits=fits,
            passive=self.passive,
            key=key,
        )

    @classmethod
    def load(cls, path, key: str = "") -> RadiationModel | None:
        """The model saved by :meth:`save`, or None if its key differs."""
        with np.load(path) as z:
            if str(z["key"]) != key:
                return None
            fits = [
                PairFit(int(r[0]), int(r[1]), "ss" if r[6] else "conv", int(r[2]), *r[3:6])
                for r in z["fits"]
            ]
            return cls(
                z["a"], z["b"], z["c"], z["conv_kernel"], z["conv_time"], fits, bool(z["passive"])
            )

    def report(self) -> str:
        lines = [
            f"radiation: {self.n_states} states, {len(self.fits)} pairs, passive: {self.passive}"
        ]
        for f in self.fits:
            lines.append(
                f"  K[{f.i},{f.j}] {f.method:4s} order {f.order:2d}  R2 K(t) {f.r2_k:.4f}"
                f"  B(w) {f.r2_b:.4f}  A(w)-Ainf {f.r2_a:.4f}"
            )
        return "\n".join(lines)


def significant_pairs(
    damping: Array,
    inertia_diag: Array,
    rel_tol: float = 0.05,
    omega: Array | None = None,
    added_mass: Array | None = None,
    added_mass_inf: Array | None = None,
) -> list[tuple]:
    """(i, j) pairs whose memory matters, by the peak over w of the normalised transfer function
    p_ij = max |B_ij + i w (A_ij - A_inf,ij)| / sqrt(m_i m_j) (B alone when A is not given):
    a diagonal pair if p_ii > 1e-4 max p_kk, an off-diagonal one if p_ij > rel_tol sqrt(p_ii p_jj).
    """
    d = 1.0 / np.sqrt(np.maximum(inertia_diag, 1e-30))
    h = np.asarray(damping, dtype=complex)
    if added_mass is not None:
        h = h + 1j * np.asarray(omega)[:, None, None] * (added_mass - added_mass_inf)
    peak = (np.abs(h) * d[None, :, None] * d[None, None, :]).max(axis=0)
    diag = np.diag(peak)
    n = peak.shape[0]
    out = []
    for i in range(n):
        for j in range(n):
            if i == j:
                keep = diag[i] > 1e-4 * diag.max()
            else:
                keep = peak[i, j] > rel_tol * np.sqrt(diag[i] * diag[j])
            if keep:
                out.append((i, j))
    return out


def _worst_r2(h: NDArray[np.complex128], fit: NDArray[np.complex128]) -> float:
    """Worst R^2 over the columns of h of its real (B) and imaginary (w (A - A_inf)) parts."""
    return min(
        min(r2(h[:, k].real, fit[:, k].real), r2(h[:, k].imag, fit[:, k].imag))
        for k in range(h.shape[1])
    )


def _column_fit(
    omega: Array,
    h: NDArray[np.complex128],
    n_pairs: int,
    n_iter: int = 10,
    weight: Array | None = None,
    res_weight: Array | None = None,
):
    """Common-pole vector fit of the responses h (nw, nresp) of one input, with H(0) = 0.

    Returns (poles, N, z): coefficients coef = N @ z (npb, nresp) in the real basis of
    :func:`_basis`, N spanning the null space of the basis at s = 0 (so that B(0) = 0).
    """
    from scipy.linalg import null_space

    s = 1j * np.asarray(omega, dtype=float)
    nw, nr = h.shape
    wt = np.ones(nw) if weight is None else np.asarray(weight, dtype=float)
    scale = np.maximum(np.abs(h).max(axis=0), 1e-300)
    hs = h / scale * wt[:, None]
    beta = np.geomspace(omega[0], omega[-1], n_pairs + 2)[1:-1] if n_pairs > 1 else [omega.mean()]
    poles = np.array([-b / 10 + 1j * b for b in beta])
    for _ in range(n_iter):
        phi = _basis(s, poles) * wt[:, None]
        npb = phi.shape[1]
        pr = np.vstack([phi.real, phi.imag])
        eqs, rhs = [], []
        for k in range(nr):  # fast VF: eliminate each response's residues by QR
            blk = -hs[:, k, None] * phi
            q, r = np.linalg.qr(np.hstack([pr, np.vstack([blk.real, blk.imag])]))
            b = q.T @ np.r_[hs[:, k].real, hs[:, k].imag]
            eqs.append(r[npb:, npb:])
            rhs.append(b[npb:])
        ct = np.linalg.lstsq(np.vstack(eqs), np.concatenate(rhs), rcond=None)[0]
        poles = _relocate(*_real_poles(poles), ct)
    if res_weight is not None:
        wt = wt * np.asarray(res_weight, dtype=float)
    phi = _basis(s, poles) * wt[:, None]
    nsp = null_space(_basis(np.array([0j]), poles).real)  # (npb, npb - 1)
    mm = np.vstack([phi.real, phi.imag]) @ nsp
    hw = h * wt[:, None]
    z = np.linalg.lstsq(mm, np.vstack([hw.real, hw.imag]), rcond=None)[0]
    return poles, nsp, z


_DEBUG = False

# Residue weights (w_max [rad/s], weight) of the default fit: the wave band of periods above
# 3.7 s weighs 10 x the rest, and below 0.8 rad/s (periods above 7.9 s) 300 x. There the flaps
# work near their hinge resonance (baseline: 0.45 rad/s with A(w)), where the motion is
# [C - w^2 (M + A)]^-1 F with C - w^2 (M + A) ~ 0.1 C, so a 1 % error of A(w) becomes a ~10 %
# error of the motion; the poles still come from the unweighted vector fit.
RESIDUE_BANDS: tuple[tuple[float, float], ...] = ((0.8, 300.0), (1.7, 10.0))


def _passivity(
    omega_data, cols, n, grid, max_iter=40, margin=1e-5, loose=1e-4, ridge=1e-6, weight=None
):
    """Perturb the column fits least-squares so that Re H(i w) is PSD on ``grid``.

    cols: list of dicts (j, rows, poles, N, z); H_ij = sum_l basis_l N z. Linearised
    constraints v^T dRe H(w_k) v = -lambda_k + margin at the violating frequencies, minimum change
    of the fit at the data frequencies, weighted by ``weight`` (KKT, solved in the multipliers).
    """
    s_data = 1j * np.asarray(omega_data)
    wt = np.ones(len(s_data)) if weight is None else np.asarray(weight, dtype=float)
    for c in cols:
        phi = _basis(s_data, c["poles"]) @ c["N"]
        q = np.vstack([phi.real, phi.imag])
        qw = q * np.r_[wt, wt][:, None]
        g = qw.T @ qw
        c["Qinv"] = np.linalg.inv(g + ridge * np.trace(q.T @ q) * np.eye(len(g)))
        c["R"] = (_basis(1j * grid, c["poles"]) @ c["N"]).real  # (ng, nz)
    ref = None
    for _ in range(max_iter):
        re = np.zeros((len(grid), n, n))
        for c in cols:
            re[:, c["rows"], c["j"]] += c["R"] @ c["z"]
        sym = 0.5 * (re + np.swapaxes(re, 1, 2))
        lam, vec = np.linalg.eigh(sym)
        if ref is None:
            ref = max(lam[:, -1].max(), 1e-300)
        l0 = lam[:, 0]
        # strictly passive over the data (where the fit is data-driven), nearly so beyond
        tol = np.where(grid <= omega_data[-1] * 1.001, 0.0, loose * ref)
        viol = l0 < -tol
        if not viol.any():
            return True
        # one constraint per violated band, at its most negative point
        bad = []
        k = 0
        while k < len(grid):
            if viol[k]:
                e = k
                while e + 1 < len(grid) and viol[e + 1]:
                    e += 1
                bad.append(k + int(np.argmin(l0[k : e + 1])))
                k = e + 1
            else:
                k += 1
        bad = np.array(bad)
        if _DEBUG:
            print("passivity iter", _, bad.size, l0.min() / ref, grid[np.argmin(l0)])
        vs = vec[bad, :, 0]  # (K, n)
        d = -lam[bad, 0] + margin * ref - tol[bad]
        K = len(bad)
        S = np.zeros((K, K))
        for c in cols:
            r = c["R"][bad]  # (K, nz)
            rq = r @ c["Qinv"] @ r.T  # (K, K)
            w = vs[:, c["rows"]] * vs[:, [c["j"]]]  # (K, nrows): v_i v_j
            S += rq * (w @ w.T)
        mu = np.linalg.lstsq(S, d, rcond=None)[0]
        for c in cols:
            r = c["R"][bad]
            w = vs[:, c["rows"]] * vs[:, [c["j"]]]
            c["z"] = c["z"] + c["Qinv"] @ r.T @ (mu[:, None] * w)
    return False


def fit_radiation(
    t: Array,
    irf: Array,
    omega: Array,
    damping: Array,
    added_mass: Array,
    added_mass_inf: Array,
    inertia_diag: Array,
    r2_target: float = 0.99999,
    r2_min: float = 0.98,
    max_order: int = 40,
    rel_tol: float = 0.05,
    force_convolution: bool = False,
    passive_band: float = 1.2,
    tail: float = 4.0,
    tail_weight: float = 0.0,
    truncate: float = 0.0,
    low_weight: float = 0.0,
    residue_bands: tuple[tuple[float, float], ...] = RESIDUE_BANDS,
    r2_weighted: float = 0.99,
    ss_prior: bool = True,
) -> RadiationModel:
    """State-space radiation memory: per velocity u_j, one common-pole fit of column j of K.

    In inertia-normalised form (D^-1/2 H D^-1/2, D = diag(M + A_inf)) the significant pairs (i, j)
    of column j are vector-fitted together on the database frequencies, H_ij(i w) = B_ij(w) +
    i w (A_ij(w) - A_inf,ij), with H(0) = 0 imposed (B(0) = 0); the order (2, 4, ...) is raised
    until every pair reaches R^2 >= ``r2_target`` on both B and A - A_inf, or ``max_order``. Beyond
    the database's last frequency (up to ``tail`` times it) weak pseudo-data (weight
    ``tail_weight``) continue H with a 1/w^2 decay, so that the fit has no wild tail.
    Passivity is then enforced: the residues are perturbed (least change of the fit) until the
    symmetric part of Re H(i w) is positive semi-definite on a grid up to ``passive_band`` times
    the highest database frequency (beyond it the fit is not data-driven), so the memory
    cannot feed energy into the platform (``passive`` says whether that was reached; the
    dynamics also checks the coupled system's eigenvalues). If then any pair is below ``r2_min``
    the whole memory is convolved with K(t) instead (dropping single pairs from a passive fit
    would break its passivity). Each column's system is finally reduced by balanced truncation
    (Hankel singular values below ``truncate`` of the largest dropped); the reported R^2 are
    those of the reduced model. R^2 of K(t) against the database's IRF is reported.

    ``residue_bands`` ((w_max, weight), ...): with the poles and order found, the residues are
    refitted with these weights at the frequencies below each w_max (first match; 1 elsewhere),
    so that the fit is near-exact where the waves are (see RESIDUE_BANDS); kept if every pair of
    the column still has R^2 >= ``r2_weighted`` on B and A - A_inf.

    ``force_convolution``: the whole memory convolved; with ``ss_prior`` the state-space fit is
    still made and, if it reaches ``r2_min`` and passivity, is the convolution kernel's prior
    (``matched_kernel``): the kernel matched from K(t) of B alone swings between the database
    frequencies where B spans decades (baseline collective flap motion: -28 MN m s at 0.395
    rad/s between the BEM's 0.13 and 1.2, which destabilises a lightly damped flap mode there).
    """
    t = np.asarray(t, dtype=float)
    omega = np.asarray(omega, dtype=float)
    n = irf.shape[1]
    nan = float("nan")
    pairs = significant_pairs(damping, inertia_diag, rel_tol, omega, added_mass, added_mass_inf)
    conv = np.zeros_like(irf)
    conv_data = (omega, damping, added_mass, added_mass_inf)
    if force_convolution and not ss_prior:
        fits = [PairFit(i, j, "conv", 0, nan, nan, nan) for i, j in pairs]
        return RadiationModel.convolution_only(t, irf, fits, conv_data)
    dh = np.sqrt(np.maximum(inertia_diag, 1e-30))
    norm = 1.0 / (dh[:, None] * dh[None, :])
    hn = (damping + 1j * omega[:, None, None] * (added_mass - added_mass_inf)) * norm
    w_tail = omega[-1] * np.geomspace(1.15, tail, 10)
    w_fit = np.r_[omega, w_tail]
    wt_fit = np.r_[
        (omega[-1] / np.maximum(omega, 0.2 * omega[-1])) ** low_weight,
        np.full(len(w_tail), tail_weight),
    ]
    res_wt = np.ones(len(w_fit))
    for w_max, weight in reversed(residue_bands):
        res_wt[w_fit < w_max] = weight
    cols = []
    for j in range(n):
        rows = [i for i, jj in pairs if jj == j]
        if not rows:
            continue
        hd = hn[:, rows, j]
        # beyond the database, a weak 1/w^2 decay from its last frequency keeps the fit tame
        hx = np.vstack([hd, hd[-1] * (omega[-1] / w_tail[:, None]) ** 2])
        best = None
        for order in range(2, max_order + 1, 2):
            poles, nsp, z = _column_fit(w_fit, hx, order // 2, weight=wt_fit)
            worst = _worst_r2(hd, _basis(1j * omega, poles) @ nsp @ z)
            if best is None or worst > best[0]:
                best = (worst, order, poles, nsp, z)
            if worst >= r2_target:
                break
        _, order, poles, nsp, z = best
        if residue_bands:  # same poles, residues weighted toward the wave band
            poles_w, nsp_w, z_w = _column_fit(
                w_fit, hx, order // 2, weight=wt_fit, res_weight=res_wt
            )
            r2w = _worst_r2(hd, _basis(1j * omega, poles_w) @ nsp_w @ z_w)
            if _DEBUG:
                print("column", j, "weighted residues: worst R2", r2w)
            if r2w >= r2_weighted:
                poles, nsp, z = poles_w, nsp_w, z_w
        if _DEBUG:
            print("column", j, "order", order, "worst R2", best[0])
        cols.append({"j": j, "rows": rows, "poles": poles, "N": nsp, "z": z, "order": order})
    # check grid: log-spaced, the data, and every pole's resonance (where narrow dips would hide)
    w_hi = passive_band * omega[-1]
    res = np.concatenate([np.abs(c["poles"].imag) for c in cols]) if cols else np.zeros(0)
    res = res[(res > omega[0] / 20) & (res < w_hi)]
    grid = np.unique(np.r_[np.geomspace(omega[0] / 20, w_hi, 1200), omega, res])
    # the least change that makes it passive is also weighted toward the wave band
    passive = _passivity(omega, cols, n, grid, weight=np.sqrt(res_wt[: len(omega)]))
    # assemble (physical units) and report
    blocks, fits = [], []
    for c in cols:
        j, rows = c["j"], c["rows"]
        a, b = _real_poles(c["poles"])
        coef = (c["N"] @ c["z"]).T  # (nrows, npb) normalised
        if truncate > 0:  # fewer states for the same input-output behaviour
            a, b, coef = balanced_truncation(a, b, coef, truncate)
        cc = np.zeros((n, a.shape[0]))
        for k, i in enumerate(rows):
            ci = coef[k] * dh[i] * dh[j]
            kw = ss_transfer(a, b, ci, omega)
            a_ij = added_mass[:, i, j] - added_mass_inf[i, j]
            rb, ra = r2(damping[:, i, j], kw.real), r2(a_ij, -kw.imag / omega)
            rk = r2(irf[:, i, j], ss_irf(a, b, ci, t))
            cc[i] = ci
            fits.append(PairFit(i, j, "ss", c["order"], rk, rb, ra))
        blocks.append((j, a, b, cc))
    # all or nothing: dropping pairs from a passive fit would break its passivity
    if min(min(f.r2_b, f.r2_a) for f in fits) < r2_min:
        fits = _convolved_fits(fits)
        return RadiationModel.convolution_only(t, irf, fits, conv_data, passive)
    if force_convolution:  # convolved, from the fit if it is passive (else K(t) of B)
        fits = _convolved_fits(fits)
        prior = _stack(blocks, n) if passive else None
        return RadiationModel.convolution_only(t, irf, fits, conv_data, passive, prior)
    A, B, C = _stack(blocks, n)
    return RadiationModel(A, B, C, conv, t, fits, passive)


def _stack(blocks: list, n: int) -> tuple[Array, Array, Array]:
    """The column systems (j, a, b, c) stacked block-diagonally into one (A, B, C)."""
    nr = sum(blk[1].shape[0] for blk in blocks)
    A = np.zeros((nr, nr))
    B = np.zeros((nr, n))
    C = np.zeros((n, nr))
    k0 = 0
    for j, a, b, cc in blocks:
        m = a.shape[0]
        A[k0 : k0 + m, k0 : k0 + m] = a
        B[k0 : k0 + m, j] = b
        C[:, k0 : k0 + m] = cc
        k0 += m
    return A, B, C


def balanced_truncation(a: Array, b: Array, c: Array, tol: float) -> tuple[Array, Array, Array]:
    """Square-root balanced truncation of a stable (A, B, C): drop Hankel singular values below
    ``tol`` times the largest (the error bound is 2 sum of the dropped ones)."""
    from scipy.linalg import cholesky, solve_continuous_lyapunov, svd

    b2 = b.reshape(len(a), -1)
    wc = solve_continuous_lyapunov(a, -b2 @ b2.T)
    wo = solve_continuous_lyapunov(a.T, -c.T @ c)
    n = len(a)
    eps = 1e-14 * max(np.trace(wc), np.trace(wo), 1e-300)
    try:
        lc = cholesky(0.5 * (wc + wc.T) + eps * np.eye(n), lower=True)
        lo = cholesky(0.5 * (wo + wo.T) + eps * np.eye(n), lower=True)
    except np.linalg.LinAlgError:
        return a, b, c
    u, hsv, vt = svd(lo.T @ lc)
    r = max(1, int(np.sum(hsv > tol * hsv[0])))
    s = np.diag(hsv[:r] ** -0.5)
    t = lc @ vt[:r].T @ s  # (n, r)
    ti = s @ u[:, :r].T @ lo.T  # (r, n)
    return ti @ a @ t, (ti @ b2).reshape((r,) + b.shape[1:]), c @ t


def ss_transfer_mimo(a: Array, b: Array, c: Array, omega: Array) -> NDArray[np.complex128]:
    """K^(w) = -C (A + i w I)^-1 B, (nw, n_out, n_in)."""
    lam, vec = np.linalg.eig(a)
    cv = c @ vec
    vb = np.linalg.solve(vec, b)
    d = 1.0 / (lam[None, :] + 1j * np.asarray(omega)[:, None])  # (nw, nr)
    return -np.einsum("ik,wk,kj->wij", cv, d, vb)


def zoh_factor(omega: Array, dt: float) -> NDArray[np.complex128]:
    """Fundamental of a force held constant over each step (zero-order hold), exp(-i w t):
    sinc(w dt / 2) exp(i w dt / 2), a delay of dt / 2."""
    x = 0.5 * np.asarray(omega, dtype=float) * dt
    return np.sinc(x / np.pi) * np.exp(1j * x)


def discrete_transfer(
    g: Array, dt: float, omega: Array, taps: NDArray[np.int64] | None = None
) -> NDArray[np.complex128]:
    """K^(w) = B(w) - i w (A(w) - A_inf) realised by the discrete convolution F_n = sum_m g_m
    u_{n - taps_m} (weights included in g; taps 0, 1, 2, ... by default) held over each step,
    for u = Re(U exp(-i w t))."""
    tm = dt * (np.arange(len(g)) if taps is None else np.asarray(taps))
    e = np.exp(1j * np.outer(omega, tm))  # (nw, nt)
    return zoh_factor(omega, dt)[:, None, None] * np.tensordot(e, g, axes=(1, 0))


def rebuild_coefficients(t: Array, k: Array, omega: Array) -> tuple[Array, Array]:
    """B(w) = int K cos(w t) dt and A(w) - A_inf = -(1/w) int K sin(w t) dt of a tabulated K(t)
    (trapezoid over its span): the diagnostic of what a kernel really gives."""
    w = np.asarray(omega, dtype=float)
    wt = np.zeros(len(t))
    wt[1:] += 0.5 * np.diff(t)
    wt[:-1] += 0.5 * np.diff(t)
    b = np.einsum("t,tw,t...->w...", wt, np.cos(np.outer(t, w)), k)
    a = -np.einsum("t,tw,t...->w...", wt, np.sin(np.outer(t, w)), k)
    return b, a / w.reshape((-1,) + (1,) * (k.ndim - 1))


CONV_SPAN = 120.0  # s: > 2 pi / d_omega of the baseline grid (83 s), so its frequencies resolve
CONV_TAPER = 0.25  # the last quarter of the span is a cosine taper to 0
# every step up to CONV_DENSE, every CONV_STRIDE-th beyond (K(t) has no content above the
# database's ~3 rad/s; 0.1 s resolves 31 rad/s): 4 x fewer products per step
CONV_DENSE = 10.0  # s
CONV_STRIDE = 5
# the change of the kernel is weighted by exp(-t / CONV_MEMORY): a correction smooth in w, so
# that Re K^(w) stays nearly positive between the database frequencies (without it, the
# baseline's flap damping dips to -3 % of its peak at 0.1-0.4 rad/s, which drives the slow
# horizontal modes: 23 % sway error at 14.7 s, 60 deg; with 30 s: -1 %, errors below 2 %)
CONV_MEMORY = 30.0  # s


def matched_kernel(
    omega: Array,
    damping: Array,
    added_mass: Array,
    added_mass_inf: Array,
    dt: float,
    span: float = CONV_SPAN,
    taper: float = CONV_TAPER,
    dense: float = CONV_DENSE,
    stride: int = CONV_STRIDE,
    rel_reg: float = 1e-12,
    memory: float = CONV_MEMORY,
    prior: Callable[[Array], Array] | None = None,
) -> tuple[NDArray[np.int64], Array]:
    """Discrete convolution weights g_m (m dt, m = 0..span/dt; trapezoid weights included) whose
    stepped convolution reproduces the BEM transfer function at every database frequency.

    Prior: ``prior(t)`` (K(t), (nt, n, n)) if given, else K0(t) = (2/pi) int B cos(w t) dw of B
    linearly interpolated on a fine grid (0.005 rad/s, so K0 does not repeat within the span);
    either cosine-tapered to 0 at ``span``. The tabulated
    K(t) alone is not enough: cut at 60 s its ringing (sharp flap resonances) is lost, and B
    truncated at the database's last frequency is not Kramers-Kronig consistent with the BEM
    A(w) (flap A(w) - A_inf rebuilt from B alone is 1-10 % off). So the least change of g
    (weighted by the taper times exp(-t / ``memory``), Tikhonov ``rel_reg``) is added that
    makes the stepped transfer
    function zoh(w) sum_m g_m exp(i w t_m) equal B(w_k) - i w_k (A(w_k) - A_inf) at the
    database frequencies and 0 at w = 0 (no memory force for a constant velocity); zoh(w)
    (:func:`zoh_factor`) is the dt/2 delay of a memory force held over each step.
    The taps are every step up to ``dense`` and every ``stride``-th step beyond (the matching
    makes the sparse sum exact at the data frequencies all the same).
    Returns (taps, g): tap indices m (in steps) and g (ntaps, n, n).
    """
    omega = np.asarray(omega, dtype=float)
    n_all = int(round(span / dt)) + 1
    n_dense = min(int(round(dense / dt)), n_all)
    taps = np.r_[np.arange(n_dense), np.arange(n_dense, n_all, max(1, int(stride)))]
    if taps[-1] != n_all - 1:
        taps = np.r_[taps, n_all - 1]
    tm = dt * taps
    nt = len(taps)
    s = np.ones(nt)
    t0 = (1.0 - taper) * span
    tail = tm > t0
    s[tail] = 0.5 * (1.0 + np.cos(np.pi * (tm[tail] - t0) / (span - t0)))
    wf = np.arange(0.005, omega[-1] + 1e-9, 0.005)
    shp = damping.shape[1:]
    b2 = damping.reshape(len(omega), -1)
    bf = np.stack([np.interp(wf, omega, b2[:, k]) for k in range(b2.shape[1])], axis=1)
    if prior is None:
        k0 = irf_from_damping(wf, bf, tm) * s[:, None]  # (nt, n*n)
    else:  # e.g. a passive state-space fit's K(t): small corrections, passive between points
        k0 = np.asarray(prior(tm)).reshape(nt, -1) * s[:, None]
    wtr = np.zeros(nt)  # trapezoid weights of the (non-uniform) taps
    wtr[1:] += 0.5 * np.diff(tm)
    wtr[:-1] += 0.5 * np.diff(tm)
    g0 = k0 * wtr[:, None]
    # real equations: Re, Im of zoh * sum g e^{i w t} at each w, and sum g = 0
    z = zoh_factor(omega, dt)
    e = z[:, None] * np.exp(1j * np.outer(omega, tm))
    W = np.vstack([e.real, e.imag, np.ones((1, nt))])  # (2 nw + 1, nt)
    h = damping - 1j * omega[:, None, None] * (added_mass - added_mass_inf)
    h2 = h.reshape(len(omega), -1)
    r = np.vstack([h2.real, h2.imag, np.zeros((1, h2.shape[1]))]) - W @ g0
    ws = W * (s * np.exp(-tm / memory)) ** 2
    gram = ws @ W.T
    gram += rel_reg * np.trace(gram) / len(gram) * np.eye(len(gram))
    g = g0 + ws.T @ np.linalg.solve(gram, r)
    return taps, g.reshape((nt,) + shp)


class Convolution:
    """Radiation memory by direct convolution at a fixed step: F(t_n) = sum_m w_m K(t_m) u_{n-m},
    held over the step [t_n, t_n + dt].

    ``kernel`` is K(t) on ``kernel_t`` (interpolated to the step, trapezoidal weights), or with
    ``taps`` the weighted discrete kernel g_m at those step indices (from
    :func:`matched_kernel`; ``kernel_t`` is then unused). The history holds the last
    taps[-1] + 1 velocities.
    """

    def __init__(
        self,
        kernel_t: Array | None,
        kernel: Array,
        dt: float,
        taps: NDArray[np.int64] | None = None,
    ):
        if taps is not None:
            self.taps = np.asarray(taps, dtype=np.int64)
            self.kernel = np.ascontiguousarray(kernel)
            n = kernel.shape[1]
            nh = int(self.taps[-1]) + 1
        else:
            nt = int(np.floor(kernel_t[-1] / dt + 1e-9)) + 1
            tk = dt * np.arange(nt)
            n = kernel.shape[1]
            kk = np.empty((nt, n, n))
            for i in range(n):
                for j in range(n):
                    kk[:, i, j] = np.interp(tk, kernel_t, kernel[:, i, j])
            w = np.full(nt, dt)
            w[0] = w[-1] = dt / 2
            self.kernel = kk * w[:, None, None]  # (nt, n, n), weights included
            self.taps = np.arange(nt)
            nh = nt
        self._dense = len(self.taps) == nh
        # (n, ntaps * n) for one matrix-vector product per step
        self._k2 = np.ascontiguousarray(self.kernel.transpose(1, 0, 2).reshape(n, -1))
        # the history in a buffer twice its length: the newest nh rows are the contiguous
        # window buf[p : p + nh] (newest first); a push moves p back, a full copy every nh pushes
        self._nh = nh
        self._buf = np.zeros((2 * nh, n))
        self._p = nh
        self.dt = dt

    @property
    def hist(self) -> Array:
        """The velocity history (view): hist[m] = u at t_n - m dt."""
        return self._buf[self._p : self._p + self._nh]

    def push(self, u: Array) -> None:
        """Record the velocity of a new step (shifts the history)."""
        if self._p == 0:
            nh = self._nh
            self._buf[nh + 1 :] = self._buf[: nh - 1]
            self._p = nh + 1
        self._p -= 1
        self._buf[self._p] = u

    def force(self) -> Array:
        """Memory force int K(s) u(t - s) ds at the newest recorded time."""
        h = self.hist if self._dense else self.hist[self.taps]
        return self._k2 @ h.reshape(-1)

    def get_state(self) -> Array:
        return self.hist.copy()

    def set_state(self, hist: Array) -> None:
        self._p = self._nh
        self._buf[self._nh :] = hist
