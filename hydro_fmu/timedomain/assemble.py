"""Assemble the time-domain hydro model from a database file and FMU-style parameters."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from hexsim_common.errors import HexsimInputError, check_finite, check_positive
from hexsim_common.logs import get_logger
from hydro_fmu.database import HydroDatabase
from hydro_fmu.parameters import HydroParameters
from hydro_fmu.timedomain.dynamics import HydroDynamics, Options, ReducedModel
from hydro_fmu.timedomain.pto import design_pto
from hydro_fmu.timedomain.waves import make_waves

log = get_logger("hydro.model")


def load_database(path: str | Path) -> HydroDatabase:
    """Read a hydro database file (BEMIO HDF5 of hydro_fmu.io.bemio); a bad file -> input error."""
    from hydro_fmu.io.bemio import read_database

    p = Path(path)
    if not p.is_file():
        raise HexsimInputError("database_file", f"hydro database not found: {p}")
    try:
        db = read_database(p)
    except HexsimInputError:
        raise
    except Exception as exc:  # noqa: BLE001 - any reader failure means a malformed file
        raise HexsimInputError(
            "database_file", f"cannot read {p}: {type(exc).__name__}: {exc}"
        ) from None
    if db.n_dof != 24:
        raise HexsimInputError("database_file", f"{p}: {db.n_dof} DOFs, expected 24")
    return db


def file_key(path: str | Path) -> str:
    """SHA-1 of a file (keys the radiation fit shipped beside a database)."""
    import hashlib

    return hashlib.sha1(Path(path).read_bytes()).hexdigest()


def fit_for(db: HydroDatabase, model: ReducedModel | None = None):
    """The radiation fit of a database (as HydroDynamics makes it)."""
    from hydro_fmu.timedomain.radiation import fit_radiation

    m = model or ReducedModel.from_database(db)
    minf = m.mass + m.added_mass_inf
    return fit_radiation(
        m.irf_time, m.irf, m.omega, m.damping, m.added_mass, m.added_mass_inf, np.diag(minf)
    )


def nonlinear_statics(db: HydroDatabase):
    """Q(q) of the database's design (exact hydrostatics + gravity of
    hydro_fmu.design.hydrostatics)."""
    import tomllib

    from hydro_fmu.design.hydrostatics import HydrostaticModel
    from hydro_fmu.design.platform import design_from_dict

    if not db.design_toml:
        raise HexsimInputError("hydrostatics", "nonlinear needs the database's design (none)")
    model = HydrostaticModel(design_from_dict(tomllib.loads(db.design_toml), "database design"))
    return model.generalized_force


def build_dynamics(
    database: str | Path | HydroDatabase,
    params: HydroParameters | None = None,
    *,
    radiation_cache: str | Path | None = None,
    **values: Any,
) -> HydroDynamics:
    """The HydroDynamics of the FMU's parameters ``params`` (hydro_fmu.parameters; default its
    defaults) with ``values`` changed (FMU names, or the triples of ``HydroParameters.make``).

    ``database``: the hydro database (``params.database_file`` is the FMU's business).
    ``radiation_cache``: an .npz of the state-space fit of this database file (made at FMU build
    time), used if its key is the database file's hash; else the fit is made here.
    ``viscous_drag``: Morison drag on the design's members and flaps (hydro_fmu.timedomain.morison;
    needs the database's design, else none, logged), ``drag_ca`` its optional inertia correction.
    """
    p = params or HydroParameters()
    if values:
        p = HydroParameters.make(**{**dataclasses.asdict(p), **values})
    db = database if isinstance(database, HydroDatabase) else load_database(database)
    rad = None
    if (
        radiation_cache is not None
        and not isinstance(database, HydroDatabase)
        and Path(radiation_cache).is_file()
    ):
        from hydro_fmu.timedomain.radiation import RadiationModel

        rad = RadiationModel.load(radiation_cache, file_key(database))
    model = ReducedModel.from_database(db)
    if rad is not None and p.radiation == 1:  # the cached fit is the convolution's prior
        conv_data = (model.omega, model.damping, model.added_mass, model.added_mass_inf)
        rad = rad.convolved(model.irf_time, model.irf, conv_data)
    if np.allclose(model.static_force, 0) and np.allclose(model.stiffness[6:, 6:], 0):
        raise HexsimInputError("database_file", "no hydrostatics (volumes / stiffness) in it")
    w_range = (float(db.omega[0]), float(db.omega[-1]))
    waves = make_waves(
        p.wave_kind,
        p.wave_height,
        p.wave_period,
        p.wave_heading,
        p.wave_gamma,
        p.wave_seed,
        p.ramp_time,
        p.wave_components,
        p.wave_period_is_te,
        p.wave_file,
        w_range=None if p.wave_kind in (2,) else w_range,
    )
    damping = np.array(
        [check_finite(f"pto_damping_{i + 1}", v) for i, v in enumerate(p.pto_damping)]
    )
    if np.any(damping < 0):
        damping = _auto_damping(db, damping, p.pto_stiffness, p.wave_period, p.wave_kind)
    k_hinge = np.maximum(np.diag(model.stiffness)[6:9], 1.0)
    inert = np.diag(model.mass + model.added_mass_inf)[6:9]
    pto = design_pto(
        damping, p.pto_stiffness, p.pto_mode, p.pto_angle, p.end_stops, k_hinge, inert
    )
    if p.hydrostatics not in (0, 1, 2):
        raise HexsimInputError("hydrostatics", f"must be 0, 1 or 2, got {p.hydrostatics}")
    if p.radiation not in (0, 1):
        raise HexsimInputError("radiation", f"must be 0 or 1, got {p.radiation}")
    d_t, d_r, d_f = (
        check_positive(n, v, allow_zero=True)
        for n, v in zip(("drag_translation", "drag_rotation", "drag_flap"), p.drag, strict=True)
    )
    opt = Options(
        dt=check_positive("internal_step", p.internal_step),
        radiation="conv" if p.radiation == 1 else "ss",
        hydrostatics="nonlinear" if p.hydrostatics else "linear",
        # 1: the exact Q(q) once per sub-step (linear C about it for the RK4 stages), 2: at
        # every RK4 stage
        statics_update="stage" if p.hydrostatics == 2 else "step",
        drag=np.r_[np.full(3, d_t), np.full(3, d_r), np.full(3, d_f)],
    )
    q_fun = nonlinear_statics(db) if p.hydrostatics else None
    drag_model = morison_drag(db, check_positive("drag_ca", p.drag_ca, allow_zero=True))
    return HydroDynamics(
        model,
        waves,
        pto,
        opt,
        nonlinear_force=q_fun,
        radiation_model=rad,
        morison=drag_model if p.viscous_drag else None,
    )


def morison_drag(db: HydroDatabase, ca: float = 0.0):
    """The Morison drag of the database's design (None, logged, if it has no design)."""
    import tomllib

    from hydro_fmu.design.platform import design_from_dict
    from hydro_fmu.timedomain.morison import MorisonDrag, drag_strips

    if not db.design_toml:
        log.info("no design in the hydro database: no Morison drag")
        return None
    design = design_from_dict(tomllib.loads(db.design_toml), "database design")
    strips = drag_strips(design, db.rho)
    return MorisonDrag(strips, db.reference_points[1:4], db.hinge_axes, db.rho, ca)


def _auto_damping(db, damping, stiffness, period, kind):
    """K_p,opt of every flap whose damping is < 0, for ``period`` with the PTO ``stiffness``
    (0 without a period)."""
    from hydro_fmu.timedomain.pto_tuning import optimal_pto_damping

    out = damping.copy()
    if not period or period <= 0:
        if kind != 0:
            raise HexsimInputError("wave_period", "needed for the automatic PTO damping")
        out[out < 0] = 0.0
        log.info("no wave period: automatic PTO damping set to 0")
        return out
    auto = optimal_pto_damping(db, float(period), pto_stiffness=stiffness)
    out[out < 0] = auto[out < 0]
    return out
