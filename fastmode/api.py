"""Python API of fast mode: ``evaluate(scenario, design=None) -> FDResult``.

from fastmode import api
r = api.evaluate("baseline-0deg")            # a built-in scenario, a TOML path or a Scenario
r.summary["wec_power_W"], r.std["pitch"], r.rao("pitch")
r = api.evaluate("baseline-0deg", realisation=True, radiation="fmu")  # the TD's own sea/model
r.wave_series("flap1", t)                    # its wave-driven flap 1 angle at times t
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fastmode.inputs import FDInputs, from_scenario
from fastmode.memo import Memo
from fastmode.model import Rotor, Solution, mean_pose, solve
from hexsim_common.errors import HexsimInputError
from hydro_fmu.database import HydroDatabase

Array = NDArray[np.float64]
COORDS = ("surge", "sway", "heave", "roll", "pitch", "yaw", "flap1", "flap2", "flap3")
W_MIN, W_MAX = 2 * math.pi / 1200.0, 6.0  # rad/s: the wind field's period (1200 s) .. 6 rad/s


@lru_cache(maxsize=4)
def _read_db(path: str) -> HydroDatabase:
    from hydro_fmu.timedomain.assemble import load_database

    return load_database(path)


def database_for(
    design: str | Path | None = None, database_file: str = "", resolution: str = "default"
) -> HydroDatabase:
    """The hydro database: of a design TOML (BEM cache, solved at ``resolution`` if absent), a
    database file, or the FMU's baseline."""
    if design is not None:
        from hydro_fmu.bem.solve import build_hydro_database
        from hydro_fmu.design.platform import load_design

        return build_hydro_database(load_design(design), resolution)
    if database_file:
        return _read_db(str(database_file))
    from hydro_fmu.io.bemio import BASELINE_FILE

    return _read_db(str(BASELINE_FILE))


def frequency_grid(n_low: int = 240, n_high: int = 330) -> tuple[Array, Array]:
    """(cell centres, cell widths): fine below 0.6 rad/s (mooring and wind), then to 6 rad/s."""
    edges = np.unique(np.r_[np.linspace(W_MIN, 0.6, n_low + 1), np.linspace(0.6, W_MAX, n_high)])
    return 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)


def wave_weights(inp: FDInputs, omega: Array, dw: Array) -> tuple[Array, Array, Array, bool]:
    """(omega, dw, variance weights of the wave amplitude, regular?) for the sea state."""
    from hydro_fmu.timedomain.waves import jonswap_spectrum

    if inp.wave_kind == 0 or inp.wave_height <= 0:
        return omega, dw, np.zeros_like(omega), False
    if inp.wave_period <= 0:
        raise HexsimInputError("waves.period", f"must be > 0, got {inp.wave_period}")
    wp = 2 * math.pi / inp.wave_period
    if inp.wave_kind == 1:
        omega, dw = np.r_[omega, wp], np.r_[dw, 0.0]
        order = np.argsort(omega)
        w = np.zeros_like(omega)
        w[-1] = (inp.wave_height / 2) ** 2 / 2
        return omega[order], dw[order], w[order], True
    # JONSWAP on the FMU's band 0.5 wp .. 5 wp, scaled to Hm0 over it (as
    # hydro_fmu.timedomain.waves)
    lo, hi = 0.5 * wp, 5.0 * wp
    edges_lo, edges_hi = omega - dw / 2, omega + dw / 2
    frac = np.clip((np.minimum(edges_hi, hi) - np.maximum(edges_lo, lo)) / dw, 0.0, 1.0)
    w = jonswap_spectrum(omega, inp.wave_height, inp.wave_period, inp.wave_gamma) * dw * frac
    if w.sum() > 0:
        w *= inp.wave_height**2 / 16 / w.sum()
    return omega, dw, w, False


@dataclass
class FDResult:
    """One frequency-domain evaluation: the solution, statistics and the summary keys."""

    inputs: FDInputs
    solution: Solution
    mean: dict[str, float] = field(default_factory=dict)
    std: dict[str, float] = field(default_factory=dict)
    expected_max: dict[str, float] = field(default_factory=dict)
    summary: dict = field(default_factory=dict)
    spectra: dict[str, Array] = field(default_factory=dict)
    channels: dict = field(default_factory=dict)  # name -> (Y_wave, Y_wind) (nw,) complex
    regular: bool = False
    # variance of each channel per independent source (the record's), in sources() order
    variance_parts: dict[str, list[float]] = field(default_factory=dict)
    sea: object = None  # the WaveField whose components are on the grid (realisation=True)
    sea_index: NDArray[np.intp] | None = None  # their positions on the grid, in the sea's order

    def rao(self, name: str) -> Array:
        """|response| per unit wave amplitude of a channel on the model's frequencies."""
        return np.abs(self.channels[name][0])

    def wave_series(self, name: str, t: Array, derivative: int = 0) -> Array:
        """The wave-driven part of channel ``name`` (its ``derivative``-th time derivative) at
        times ``t`` [s] for the sea realisation (evaluate(..., realisation=True))."""
        if self.sea is None:
            raise HexsimInputError("realisation", "evaluate(..., realisation=True) first")
        w, a = self.sea.omega, self.sea.amplitude
        y = self.channels[name][0][self.sea_index] * (-1j * w) ** derivative
        return (np.exp(-1j * np.outer(np.asarray(t, dtype=float), w)) @ (y * a)).real


def fmu_sea(inp: FDInputs, db: HydroDatabase):
    """The hydro FMU's own irregular sea for the scenario (its seed and components; no ramp)."""
    from hydro_fmu.timedomain.waves import make_waves

    if inp.wave_kind != 2:
        raise HexsimInputError("waves.kind", "a realisation needs a JONSWAP sea")
    h = inp.hydro
    return make_waves(
        2, inp.wave_height, inp.wave_period, inp.wave_heading, inp.wave_gamma,
        int(h.get("wave_seed", 1)), 0.0, int(h.get("wave_components", 200)),
        bool(h.get("wave_period_is_te", False)),
    )  # fmt: skip


def sea_grid(sea, omega: Array, dw: Array) -> tuple[Array, Array, Array, NDArray[np.intp]]:
    """(omega, dw, wave variance weights, positions of the sea's components): the model's cells
    outside the sea's band, its components inside it (cells: midpoints between them, weights
    |a_k|^2 / 2)."""
    order = np.argsort(sea.omega)
    wk = np.asarray(sea.omega, dtype=float)[order]
    if wk.size < 2:
        raise HexsimInputError("waves", "a realisation needs >= 2 components")
    mid = 0.5 * (wk[1:] + wk[:-1])
    edges = np.r_[2 * wk[0] - mid[0], mid, 2 * wk[-1] - mid[-1]]
    keep = (omega + dw / 2 <= edges[0]) | (omega - dw / 2 >= edges[-1])
    om = np.r_[omega[keep], wk]
    cells = np.r_[dw[keep], np.diff(edges)]
    weights = np.r_[np.zeros(keep.sum()), 0.5 * np.abs(np.asarray(sea.amplitude)[order]) ** 2]
    pos = np.argsort(om)
    rank = np.empty_like(pos)
    rank[pos] = np.arange(pos.size)
    index = np.empty(wk.size, dtype=np.intp)
    index[order] = rank[keep.sum() + np.arange(wk.size)]
    return om[pos], cells[pos], weights[pos], index


def _pto(inp: FDInputs, db: HydroDatabase) -> Array:
    """PTO damping per flap with the FMU's rule: < 0 -> K_p,opt at the wave period (0 without)."""
    from hydro_fmu.timedomain.pto_tuning import optimal_pto_damping

    d = np.asarray(inp.pto_damping, dtype=float).copy()
    if np.any(d < 0):
        if inp.wave_period > 0 and inp.wave_kind != 0:
            auto = optimal_pto_damping(db, inp.wave_period, pto_stiffness=inp.pto_stiffness)
            d[d < 0] = auto[d < 0]
        else:
            d[d < 0] = 0.0
    return d


def _rotor(inp: FDInputs, omega: Array, dw: Array, linearisation: str, normal: float | None):
    """(Rotor or None, variance weights of the rotor-effective wind). ``normal``: n . d, the
    rotor-normal share of the wind at the mean pose (None: the shaft tilt alone)."""
    from fastmode.turbine import ensemble_mean, gaussian_ensemble, operating_point, turbine_setup
    from fastmode.wind import rotor_wind_spectrum
    from turbine_fmu.controller import BuiltinController

    w_wind = np.zeros_like(omega)
    if inp.wind_speed <= 3.0:
        return None, w_wind
    if linearisation not in ("statistical", "mean"):
        raise HexsimInputError("linearisation", f"statistical or mean, got {linearisation!r}")
    tab, spec, params = turbine_setup(inp.turbine)
    ctl = _controller(tab, spec, params, BuiltinController)
    if normal is None:
        d = (math.cos(inp.wind_direction), math.sin(inp.wind_direction), 0.0)
        normal = float(np.dot(spec.shaft_axis_body, d))
    if inp.wind_kind == 1 and inp.turbulence_intensity > 0:
        s = rotor_wind_spectrum(omega, inp.wind_speed, inp.turbulence_intensity,
                                spec.hub_body[2], spec.rotor_radius)  # fmt: skip
        w_wind = s * dw
    un = inp.wind_speed * normal  # the rotor-normal mean wind (the controller's measurement)
    op = operating_point(tab, spec, ctl, un)
    ens, residual = [], {}
    if linearisation == "statistical" and w_wind.sum() > 0:
        from fastmode.turbine import hermite_residuals

        sigma = float(np.sqrt(w_wind.sum())) * normal
        ens = gaussian_ensemble(tab, spec, ctl, un, sigma)
        op = ensemble_mean(ens, un)
        shapes = _chaos(omega, dw, w_wind / np.where(dw > 0, dw, 1.0))
        var = hermite_residuals(tab, spec, ctl, un, sigma)
        residual = {k: sum(vn * sh for vn, sh in zip(v, shapes, strict=True))
                    for k, v in var.items()}  # fmt: skip
    rotor = Rotor(op, spec, params, inp.wind_direction, tab, ctl, ens, residual, inp.wind_speed)
    return rotor, w_wind


_CTL, _PLANT, _HYDRO, _GRID = Memo(1), Memo(1), Memo(1), Memo(4)


def _hydro(db: HydroDatabase, omega: Array, heading: float):
    """The 9-DOF coefficients of ``db`` on ``omega`` (kept for the last database and grid)."""
    from fastmode.hydro import hydro_fd

    key = (id(db), float(heading), omega.tobytes())
    return _HYDRO.get(key, lambda: hydro_fd(db, omega, heading), keep=db)


def _morison(db: HydroDatabase, omega: Array, heading: float):
    """:func:`fastmode.drag.morison_term` of ``db`` on ``omega`` (kept per database and grid)."""
    from fastmode.drag import morison_term

    key = ("morison", id(db), float(heading), omega.tobytes())
    return _GRID.get(key, lambda: morison_term(db, omega, heading), keep=db)


def _chaos(omega: Array, dw: Array, spectrum: Array) -> list[Array]:
    """:func:`fastmode.wind.chaos_spectra` (kept per grid and wind spectrum)."""
    from fastmode.wind import chaos_spectra

    key = ("chaos", omega.tobytes(), dw.tobytes(), spectrum.tobytes())
    return _GRID.get(key, lambda: chaos_spectra(omega, dw, spectrum))


def _controller(tab, spec, params, cls):
    """The built-in controller of ``params`` (kept for the last one); its plant schedule, which
    the pitch loop's omega_pc and zeta_pc and the floating feedback kp_float do not change, kept
    per turbine (``_PLANT``)."""
    from dataclasses import replace

    from turbine_fmu.controller import pitch_gains, plant_schedule

    key = (id(tab.data), repr(spec), repr(params))
    plant_params = replace(params, omega_pc=0.0, zeta_pc=0.0, kp_float=0.0)
    pkey = (id(tab.data), repr(spec), repr(plant_params))

    def build():
        plant = _PLANT.get(pkey, lambda: plant_schedule(tab, spec, params), keep=tab)
        return cls(tab, spec, params, tuning=pitch_gains(plant, spec, params))

    return _CTL.get(key, build, keep=tab)


def evaluate(
    scenario,
    design: str | Path | None = None,
    drag: bool | None = None,
    linearisation: str = "statistical",
    resolution: str = "default",
    realisation: bool = False,
    radiation: str = "bem",
    database: HydroDatabase | None = None,
    **solve_kw,
) -> FDResult:
    """Solve ``scenario`` (name, path or Scenario) in the frequency domain.

    ``linearisation`` of the rotor in turbulent wind: "statistical" (slopes and means averaged
    over the rotor-effective wind's Gaussian distribution) or "mean" (at the mean wind only).
    ``drag``: None follows the scenario's hydro.viscous_drag (default on when available).
    ``realisation``: the grid carries the hydro FMU's own sea components of the scenario (its
    seed) instead of the continuous spectrum, so that ``FDResult.wave_series`` gives the
    wave-driven response to the very sea the time domain sees. ``radiation``: "bem" (the
    database's A(w), B(w)) or "fmu" (the hydro FMU's own fitted radiation model,
    ``fastmode.hydro.fmu_radiation``: its system exactly, fit errors included)."""
    from fastmode.mooring import Mooring
    from orchestrator.scenarios import Scenario, load_scenario

    t0 = time.perf_counter()
    scen = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    inp = from_scenario(scen)
    db = database or database_for(design, inp.hydro.get("database_file", ""), resolution)
    omega, dw = frequency_grid()
    sea = index = None
    if realisation:
        sea = fmu_sea(inp, db)
        omega, dw, w_wave, index = sea_grid(sea, omega, dw)
        regular = False
    else:
        omega, dw, w_wave, regular = wave_weights(inp, omega, dw)
    m = inp.mooring
    mooring = Mooring(m.get("table_file") or None, np.diag([
        float(m.get(k, 0.0)) for k in ("damping_x", "damping_y", "damping_z",
        "damping_roll", "damping_pitch", "damping_yaw")]))  # fmt: skip
    use_drag = bool(inp.hydro.get("viscous_drag", True)) if drag is None else drag
    term = _morison(db, omega, inp.wave_heading) if use_drag else None
    hydro = _hydro(db, omega, inp.wave_heading)
    if radiation not in ("bem", "fmu"):
        raise HexsimInputError("radiation", f"bem or fmu, got {radiation!r}")
    if radiation == "fmu":
        from fastmode.hydro import fmu_radiation

        hydro = fmu_radiation(db, hydro)
    pto = _pto(inp, db)
    rotor, w_wind = _rotor(inp, omega, dw, linearisation, None)
    for _ in range(4):  # the rotor-normal wind at the mean pitch, which the thrust sets
        if rotor is None:
            break
        normal = rotor.normal(mean_pose(db, hydro, inp.pto_stiffness, mooring, rotor)[:6])
        if abs(normal * inp.wind_speed - rotor.op.wind) < 1e-3:  # m/s
            break
        rotor, w_wind = _rotor(inp, omega, dw, linearisation, normal)
    w_res = rotor.residual.get("thrust") if rotor is not None and rotor.residual else None
    sol = solve(db, omega, inp.wave_heading, w_wave, w_wind, pto, inp.pto_stiffness, mooring,
                rotor, term, hydro=hydro, weights_res=w_res, **solve_kw)  # fmt: skip
    res = FDResult(inp, sol, regular=regular, sea=sea, sea_index=index)
    from fastmode.outputs import fill

    fill(res, dw)
    res.summary["wall_time_s"] = time.perf_counter() - t0
    return res
