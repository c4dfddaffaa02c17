"""Wind inflow: steady, steps, turbulent full-field (generated or TurbSim ``.bts``).

The turbulent generator is Veers' method (Sandia SAND88-0152): the longitudinal component on a
y-z grid in the rotor plane, with the IEC 61400-1 (Ed. 3) Kaimal spectrum and exponential
coherence, correlated per frequency by a Cholesky factor and summed by inverse FFT. The field is
periodic in time (duration ``duration``), so a run longer than that wraps around. Only the
longitudinal (u) component is generated: it is the one that sets the rotor-normal wind; the
TurbSim reader keeps u as well.

Sampling is bilinear in y, z and linear in time: :meth:`WindField.sample_points` in plain-Python
scalar arithmetic, :meth:`WindField.sample_at` by the compiled sampler of ``turbine_fmu.kernels``
where it loads (the same numbers to the bit; Linux x86-64 prebuilt), else by the former. The FMU
samples the field at the hub and along the three rotating blades every step.
"""

from __future__ import annotations

import ctypes
import math
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hexsim_common.errors import HexsimInputError
from turbine_fmu.kernels import wind_sampler


def kaimal_spectrum(f: np.ndarray, sigma: float, mean: float, length: float) -> np.ndarray:
    """One-sided IEC Kaimal spectrum of u: S(f) = 4 sigma^2 L/U / (1 + 6 f L/U)^(5/3)."""
    lu = length / mean
    return 4 * sigma**2 * lu / (1 + 6 * f * lu) ** (5 / 3)


def iec_lengths(hub_height: float) -> tuple[float, float]:
    """IEC 61400-1 Ed. 3 integral scale of u and coherence scale: both 8.1 Lambda_1."""
    lam = 0.7 * hub_height if hub_height < 60 else 42.0
    return 8.1 * lam, 8.1 * lam


@dataclass
class WindField:
    """u(t, y, z) on a regular grid; y lateral (to the left looking downwind), z height."""

    u: np.ndarray  # (nt, ny, nz)
    dt: float
    y0: float
    dy: float
    z0: float
    dz: float
    periodic: bool = True

    def __post_init__(self):
        self.nt, self.ny, self.nz = self.u.shape
        # frames as Python lists for fast scalar sampling: frames[k][iy * nz + iz], each made on
        # first use (a run visits the frames of its own duration only; no up-front copy of all)
        self._rows = np.ascontiguousarray(self.u, dtype=float).reshape(self.nt, -1)
        self._frames: list[list[float] | None] = [None] * self.nt
        ny, nz = self.ny - 1, self.nz - 1  # the last cell's index + 1, in y and z
        self._grid = (float(self.y0), float(self.dy), float(self.z0), float(self.dz), self.nz,
                      float(ny), float(nz), ny, nz, ny - 1, nz - 1)  # sample_points' constants
        self._kernel = wind_sampler()
        if self._kernel is not None:  # the compiled sampler reads the frames in self._rows
            self._grid_c = (ctypes.c_double * 7)(*self._grid[:5], ny, nz)
            self._c_frames = (self._rows.ctypes.data, self._rows.strides[0],
                              ctypes.addressof(self._grid_c))  # fmt: skip
            self._buffers: dict[int, tuple] = {}

    @property
    def duration(self) -> float:
        return self.nt * self.dt if self.periodic else (self.nt - 1) * self.dt

    def frame(self, k: int) -> list[float]:
        """Frame ``k`` as a flat list (index iy * nz + iz)."""
        fr = self._frames[k]
        if fr is None:
            fr = self._frames[k] = self._rows[k].tolist()
        return fr

    def _frame_index(self, t: float) -> tuple[int, int, float]:
        """The indices of the two frames around time t and the weight of the second."""
        x = t / self.dt
        if self.periodic:
            x = x % self.nt
            k = int(x)
            k1 = (k + 1) % self.nt
        else:
            x = min(max(x, 0.0), self.nt - 1.0)
            k = min(int(x), self.nt - 2)
            k1 = k + 1
        return k, k1, x - k

    def frame_weights(self, t: float) -> tuple[list[float], list[float], float]:
        """The two frames around time t and the weight of the second."""
        k, k1, w = self._frame_index(t)
        frames = self._frames
        fa, fb = frames[k], frames[k1]
        if fa is None:
            fa = self.frame(k)
        if fb is None:
            fb = self.frame(k1)
        return fa, fb, w

    def sample_at(self, t: float, ys, zs) -> list[float]:
        """:meth:`sample_points` at time t (between the frames of :meth:`frame_weights`), by
        the compiled sampler (``turbine_fmu.kernels``: the same numbers) when there is one."""
        kernel = self._kernel
        if kernel is None:
            return self.sample_points(*self.frame_weights(t), ys, zs)
        k, k1, w = self._frame_index(t)
        n = len(ys)
        c = self._buffers.get(n)
        if c is None:
            c = self._buffers[n] = self._c_buffers(n)
        buf, pack, pts_at, out_at, out = c
        pack(buf, 0, *ys, *zs)
        base, row, grid_at = self._c_frames
        if kernel(base + k * row, base + k1 * row, w, grid_at, pts_at, n, out_at):
            return self.sample_points(*self.frame_weights(t), ys, zs)  # a NaN: raises there
        return out[:]

    def _c_buffers(self, n: int) -> tuple:
        """The compiled sampler's buffer for n points (y, z; out), its packer and addresses."""
        buf = (ctypes.c_double * (3 * n))()
        at = ctypes.addressof(buf)
        out = (ctypes.c_double * n).from_buffer(buf, 16 * n)
        return buf, struct.Struct(f"{2 * n}d").pack_into, at, at + 16 * n, out

    def sample_points(self, fa, fb, w: float, ys, zs) -> list[float]:
        """:meth:`sample` at the points (ys[i], zs[i]), in one call (the same arithmetic)."""
        y0, dy, z0, dz, nzs, fny, fnz, ny, nz, ny1, nz1 = self._grid
        out = []
        put = out.append
        for y, z in zip(ys, zs, strict=True):
            gy = (y - y0) / dy
            gz = (z - z0) / dz
            if gy < 0.0:
                gy = 0.0
            elif gy > ny:
                gy = fny
            if gz < 0.0:
                gz = 0.0
            elif gz > nz:
                gz = fnz
            iy = int(gy)
            if iy > ny1:
                iy = ny1
            iz = int(gz)
            if iz > nz1:
                iz = nz1
            fy = gy - iy
            fz = gz - iz
            ey = 1.0 - fy  # (the same number as 1 - fy, by the float operation)
            ez = 1.0 - fz
            i00 = iy * nzs + iz
            i01 = i00 + 1
            i10 = i00 + nzs
            i11 = i10 + 1
            a = (fa[i00] * ez + fa[i01] * fz) * ey + (fa[i10] * ez + fa[i11] * fz) * fy
            b = (fb[i00] * ez + fb[i01] * fz) * ey + (fb[i10] * ez + fb[i11] * fz) * fy
            put(a + (b - a) * w)
        return out

    def sample(self, fa: list[float], fb: list[float], w: float, y: float, z: float) -> float:
        """u at (y, z) between frames ``fa`` and ``fb`` (weight ``w`` on ``fb``); clamped."""
        gy = (y - self.y0) / self.dy
        gz = (z - self.z0) / self.dz
        ny, nz = self.ny - 1, self.nz - 1
        gy = 0.0 if gy < 0.0 else (float(ny) if gy > ny else gy)
        gz = 0.0 if gz < 0.0 else (float(nz) if gz > nz else gz)
        iy = min(int(gy), ny - 1)
        iz = min(int(gz), nz - 1)
        fy, fz = gy - iy, gz - iz
        i00 = iy * self.nz + iz
        i10 = i00 + self.nz
        a = (fa[i00] * (1 - fz) + fa[i00 + 1] * fz) * (1 - fy) + (
            fa[i10] * (1 - fz) + fa[i10 + 1] * fz
        ) * fy
        b = (fb[i00] * (1 - fz) + fb[i00 + 1] * fz) * (1 - fy) + (
            fb[i10] * (1 - fz) + fb[i10 + 1] * fz
        ) * fy
        return a + (b - a) * w


_BLOCK = 16  # frequencies per block of Cholesky factorisations in generate_turbulence


def generate_turbulence(
    mean: float,
    ti: float,
    hub_height: float,
    seed: int,
    duration: float = 1200.0,
    dt: float = 0.1,
    width: float = 140.0,
    n: int = 9,
    shear: float = 0.0,
) -> WindField:
    """Kaimal/IEC turbulent u on an n x n grid of side ``width`` centred at hub height (Veers).

    ``ti`` is sigma_u / mean at the hub; the mean profile is a power law with exponent ``shear``.
    ``n`` should be odd so that a grid point sits at the hub.
    """
    if not mean > 0:
        raise HexsimInputError("wind_speed", f"must be > 0 for turbulent wind, got {mean}")
    if not 0 <= ti < 1:
        raise HexsimInputError("turbulence_intensity", f"must be within [0, 1), got {ti}")
    nt = int(round(duration / dt))
    nt += nt % 2
    half = width / 2
    ys = np.linspace(-half, half, n)
    zs = hub_height + np.linspace(-half, half, n)
    if zs[0] <= 0:
        zs = np.linspace(1.0, hub_height + half, n)
    Y, Z = np.meshgrid(ys, zs, indexing="ij")
    y, z = Y.ravel(), Z.ravel()
    sigma = ti * mean
    lu, lc = iec_lengths(hub_height)
    f = np.fft.rfftfreq(nt, dt)[1:]
    df = 1.0 / (nt * dt)
    amp = np.sqrt(kaimal_spectrum(f, sigma, mean, lu) * df / 2)  # per complex Fourier coefficient
    dist = np.hypot(y[:, None] - y[None, :], z[:, None] - z[None, :])
    rng = np.random.default_rng(seed)
    npts = y.size
    coeff = np.zeros((f.size + 1, npts), dtype=complex)
    phases = np.multiply(2j * np.pi, rng.random((f.size, npts)))
    np.exp(phases, out=phases)  # (in place: the same numbers as np.exp(2j pi r), no temporary)
    dmin = dist[dist > 0].min()
    eye = np.eye(npts)
    # coherent up to the first frequency where the coherence is negligible: independent beyond
    n_coh = f.size
    for i, fi in enumerate(f.tolist()):
        if math.exp(-12 * fi * dmin / mean) < 1e-6:
            n_coh = i
            break
    np.multiply(amp[n_coh:, None], phases[n_coh:], out=coeff[n_coh + 1 :])
    # the coherent frequencies in blocks: coherence matrices and their Cholesky factors stacked,
    # the coherence evaluated once per distinct distance and spread to the point pairs (element
    # by element the same arithmetic as one frequency and one pair at a time: same numbers)
    du, inv = np.unique(dist, return_inverse=True)
    inv = inv.reshape(-1)
    d2 = (0.12 * du / lc) ** 2
    for i0 in range(0, n_coh, _BLOCK):
        fb = f[i0 : min(i0 + _BLOCK, n_coh)]
        coh = np.exp(-12 * np.sqrt((fb[:, None] * du / mean) ** 2 + d2))
        L = np.linalg.cholesky(coh[:, inv].reshape(fb.size, npts, npts) + 1e-10 * eye)
        i1 = i0 + fb.size
        coeff[i0 + 1 : i1 + 1] = amp[i0:i1, None] * (L @ phases[i0:i1, :, None])[:, :, 0]
    coeff[-1] = coeff[-1].real  # Nyquist term real
    # u(t) = sum 2 Re(c_k e^{i w t}); irfft(X)*nt = X0 + 2 Re sum X_k e^{...}
    fluct = np.fft.irfft(coeff, n=nt, axis=0)
    fluct *= nt
    # as TurbSim's ScaleIEC = 1: scale all points alike so the hub point has sigma exactly (the
    # finite record and the phases' randomness otherwise leave it a few per cent off)
    hub = np.argmin(np.hypot(y, z - hub_height))
    s_hub = fluct[:, hub].std()
    if s_hub > 0:
        fluct *= sigma / s_hub
    profile = mean * (np.maximum(z, 1e-3) / hub_height) ** shear
    fluct += profile[None, :]
    u = fluct.reshape(nt, n, n)
    return WindField(u, dt, float(ys[0]), float(ys[1] - ys[0]), float(zs[0]), float(zs[1] - zs[0]))


# -- TurbSim binary full-field files ------------------------------------------------------------
def read_bts(path: str | Path) -> tuple[WindField, float, float]:
    """Read a TurbSim ``.bts`` file: the u field, the hub wind speed and hub height."""
    path = Path(path)
    if not path.is_file():
        raise HexsimInputError("wind_file", f"file not found: {path}")
    raw = path.read_bytes()
    try:
        (ident,) = struct.unpack_from("<h", raw, 0)
        nz, ny, ntwr, nt = struct.unpack_from("<4i", raw, 2)
        dz, dy, dt, uhub, zhub, zbot = struct.unpack_from("<6f", raw, 18)
        scal = struct.unpack_from("<6f", raw, 42)
        (nchar,) = struct.unpack_from("<i", raw, 66)
        off = 70 + nchar
        npts = ny * nz
        count = (npts + ntwr) * 3 * nt
        data = np.frombuffer(raw, dtype="<i2", count=count, offset=off).astype(float)
    except (struct.error, ValueError):
        raise HexsimInputError("wind_file", f"not a TurbSim .bts file: {path}") from None
    if ident not in (7, 8) or min(nz, ny, nt) < 2:
        raise HexsimInputError("wind_file", f"not a TurbSim full-field .bts file: {path}")
    data = data.reshape(nt, npts + ntwr, 3)[:, :npts, :]
    u = (data[:, :, 0] - scal[1]) / scal[0]
    u = u.reshape(nt, nz, ny).transpose(0, 2, 1)  # y fastest in the file
    y0 = -0.5 * (ny - 1) * dy
    return WindField(u, dt, y0, dy, zbot, dz, periodic=False), float(uhub), float(zhub)


def write_bts(path: str | Path, field: WindField, uhub: float, zhub: float) -> Path:
    """Write the u field as a TurbSim ``.bts`` file (v = w = 0), e.g. to share a generated wind."""
    path = Path(path)
    u = field.u.transpose(0, 2, 1)  # (nt, nz, ny)
    umin, umax = float(u.min()), float(u.max())
    slope_u = 65000.0 / max(umax - umin, 1e-6)
    off_u = -32500.0 - slope_u * umin
    desc = b"hexsim generated field (u only)"
    head = struct.pack("<h4i", 7, field.nz, field.ny, 0, field.nt)
    head += struct.pack("<6f", field.dz, field.dy, field.dt, uhub, zhub, field.z0)
    head += struct.pack("<6f", slope_u, off_u, 1.0, 0.0, 1.0, 0.0)
    head += struct.pack("<i", len(desc)) + desc
    q = np.zeros((field.nt, field.nz * field.ny, 3), dtype="<i2")
    q[:, :, 0] = np.round(u.reshape(field.nt, -1) * slope_u + off_u).astype("<i2")
    path.write_bytes(head + q.tobytes())
    return path


# -- step sequences -----------------------------------------------------------------------------
def parse_steps(text: str) -> list[tuple[float, float]]:
    """Parse ``"0:10, 100:14"`` (time [s]: wind speed [m/s]) into a sorted list."""
    out = []
    for item in text.replace(";", ",").split(","):
        if not item.strip():
            continue
        try:
            t, v = (float(s) for s in item.split(":"))
        except ValueError:
            raise HexsimInputError(
                "wind_steps", f"expected 'time:speed, ...', got {text!r}"
            ) from None
        if not (math.isfinite(t) and math.isfinite(v)) or v < 0:
            raise HexsimInputError("wind_steps", f"bad step {item!r}: need finite time, speed >= 0")
        out.append((t, v))
    if not out:
        raise HexsimInputError("wind_steps", "no steps given")
    return sorted(out)


def step_value(steps: list[tuple[float, float]], t: float) -> float:
    """Piecewise-constant wind speed of a step sequence at time t."""
    v = steps[0][1]
    for ts, vs in steps:
        if t >= ts:
            v = vs
        else:
            break
    return v
