"""Capytaine BEM of the platform and its three flaps together: the solver settings, the solve,
and the whole chain from a design to its frequency-domain hydro database (cached).

The four bodies are one capytaine ``Multibody`` of 24 DOFs (``bodies``), so the hydrodynamic
interaction between them is included; the database is filled from the solve by ``postpro``.

Solved per frequency: radiation of all 24 DOFs and diffraction for every heading (capytaine
reuses one LU decomposition per frequency, so a heading costs one back-substitution: the default
is 0..355 deg by 5 deg, 72 headings, the heading study's own grid; HydroDatabase.excitation_at
interpolates linearly between headings for any other — good to ~1 % below 1 rad/s, but the
flaps' diffraction is so directional at short waves that interpolating over 20 deg is off by
10-100 % above 1.2 rad/s, hence the fine heading grid). Also the radiation problems at omega = inf
(infinite-frequency added mass). Radiation impulse responses K(t) from B(omega):
``radiation.irf_from_damping``. Above k h = 2 pi the solver uses the
deep-water Green function (a third of the cost; the depth terms are then below 4e-6).

Conventions: capytaine's (see ``hydro_fmu.database``): exp(-i omega t), excitation per unit wave
amplitude, headings the direction of travel, counter-clockwise from +x. Matrices are stored
[influenced DOF i (force), radiating DOF j (motion)].
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import asdict, dataclass, field

import numpy as np
from numpy.typing import NDArray

from hexsim_common.constants import RHO_WATER, WATER_DEPTH, G
from hexsim_common.errors import HexsimInputError
from hydro_fmu.bem.bodies import dof_names, make_multibody
from hydro_fmu.bem.postpro import capytaine_hydrostatic_stiffness, database_from_result
from hydro_fmu.bem.wave_theory import wavenumber
from hydro_fmu.database import HydroDatabase

LOG = logging.getLogger(__name__)

Array = NDArray[np.float64]
RESOLUTIONS = ("coarse", "default", "fine")


@dataclass(frozen=True)
class BemSettings:
    """Solver settings of one hydro-database solve (all of them enter the cache key)."""

    omega_min: float = 0.05  # rad/s
    omega_max: float = 3.0  # rad/s
    n_omega: int = 40  # linearly spaced (uniform spacing keeps the IRF integral clean)
    headings_deg: tuple[float, ...] = tuple(float(b) for b in range(0, 360, 5))
    water_depth: float = WATER_DEPTH  # m; np.inf for deep water
    rho: float = RHO_WATER
    g: float = G
    lid: bool = True  # internal lids against irregular frequencies
    lid_depth: float = 0.05  # m below the free surface
    irf_t_end: float = 60.0  # s
    irf_dt: float = 0.05  # s
    method: str = "indirect"
    deep_kh: float = 2.0 * np.pi  # above this k h the solver uses its deep-water Green function
    batched: bool = True  # all problems of a frequency in one multi-RHS solve (same equations)
    extra: dict[str, str] = field(default_factory=dict)

    def omegas(self) -> Array:
        return np.linspace(self.omega_min, self.omega_max, self.n_omega)

    def headings(self) -> Array:
        return np.radians(np.asarray(self.headings_deg, dtype=float))

    def irf_time(self) -> Array:
        return np.arange(0.0, self.irf_t_end + 0.5 * self.irf_dt, self.irf_dt)

    def as_dict(self) -> dict:
        d = asdict(self)
        d["headings_deg"] = list(self.headings_deg)
        return d

    def validate(self) -> None:
        if not (0.0 < self.omega_min < self.omega_max):
            raise HexsimInputError("omega_min/omega_max", "need 0 < omega_min < omega_max")
        if self.n_omega < 2:
            raise HexsimInputError("n_omega", f"need at least 2 frequencies, got {self.n_omega}")
        if len(self.headings_deg) < 1:
            raise HexsimInputError("headings_deg", "need at least one heading")
        if not self.water_depth > 0.0:
            raise HexsimInputError("water_depth", f"must be positive, got {self.water_depth}")
        if self.method not in ("indirect", "direct"):
            raise HexsimInputError("method", f"'indirect' or 'direct', got {self.method!r}")


def default_settings(resolution: str = "default") -> BemSettings:
    """Solver settings for a mesh resolution level (the frequencies and headings do not change)."""
    if resolution not in RESOLUTIONS:
        raise HexsimInputError("resolution", f"one of {RESOLUTIONS}, got {resolution!r}")
    return BemSettings()


@dataclass
class BemResult:
    """What one solve gives: capytaine's dataset (for its netCDF) plus the inf-frequency matrix."""

    dataset: object  # xarray.Dataset from capytaine.assemble_dataset
    added_mass_inf: Array  # (24, 24) [influenced, radiating]
    n_panels: int
    n_lid_panels: int
    solve_time_s: float


def effective_depth(omega: float, settings: BemSettings) -> float:
    """The depth given to the solver at omega: infinite once k h > ``deep_kh`` (h > lambda for
    2 pi); the finite-depth terms then scale as exp(-2 k h) < 4e-6, and the deep-water Green
    function costs a third of the finite-depth one."""
    h = settings.water_depth
    if np.isinf(h) or not np.isfinite(omega):
        return np.inf
    return np.inf if wavenumber(omega, h, settings.g)[0] * h > settings.deep_kh else h


def solve_bem(multibody, settings: BemSettings, *, progress: bool = False) -> BemResult:
    """Radiation (24 DOFs) and diffraction (all headings) at every frequency, plus omega = inf.

    One frequency at a time (capytaine keeps one influence matrix and its LU decomposition for
    all problems of a frequency). omega = inf is solved in deep water (the bottom at 200 m
    changes A_inf of bodies of 20 m draft by far less than the mesh error).
    """
    import capytaine as cpt
    import xarray as xr

    settings.validate()
    dofs = dof_names()
    solver = cpt.BEMSolver(method=settings.method)
    lam_min = 2.0 * np.pi / wavenumber(settings.omega_max, np.inf, settings.g)[0]
    if lam_min < multibody.minimal_computable_wavelength:
        LOG.warning(
            "mesh too coarse for the shortest waves: wavelength %.1f m at %.2f rad/s is below "
            "8 panel radii (%.1f m); coefficients there are approximate",
            lam_min,
            settings.omega_max,
            multibody.minimal_computable_wavelength,
        )
    t0 = time.perf_counter()
    weights = pressure_weights(multibody)
    groups: dict[float, list] = {}
    omegas = settings.omegas()
    for n, w in enumerate(omegas):
        depth = effective_depth(w, settings)
        common = dict(water_depth=depth, rho=settings.rho, g=settings.g)
        problems = [
            cpt.RadiationProblem(body=multibody, omega=w, radiating_dof=d, **common) for d in dofs
        ]
        problems += [
            cpt.DiffractionProblem(body=multibody, omega=w, wave_direction=b, **common)
            for b in settings.headings()
        ]
        if settings.batched:
            results = solve_batched(solver.engine, problems, weights)
        else:
            results = solver.solve_all(problems, keep_details=False, progress_bar=False)
        failed = [r for r in results if hasattr(r, "exception")]
        if failed:
            raise RuntimeError(f"{len(failed)} BEM problems failed at omega={w}: {failed[0]}")
        groups.setdefault(depth, []).extend(results)
        msg = f"BEM omega {n + 1}/{len(omegas)} = {w:.3f} rad/s, {time.perf_counter() - t0:.0f} s"
        LOG.info(msg)
        if progress:
            print(msg, flush=True)
    common = dict(water_depth=np.inf, rho=settings.rho, g=settings.g)
    inf_problems = [
        cpt.RadiationProblem(body=multibody, omega=np.inf, radiating_dof=d, **common) for d in dofs
    ]
    inf_results = solver.solve_all(inf_problems, keep_details=False, progress_bar=False)
    elapsed = time.perf_counter() - t0
    parts = []
    for results in groups.values():
        part = cpt.assemble_dataset(results, hydrostatics=False)
        part = part.drop_vars("water_depth", errors="ignore")
        parts.append(part)
    ds = xr.concat(parts, dim="omega", coords="minimal", compat="override", join="outer")
    ds = ds.sortby("omega").assign_coords(water_depth=float(settings.water_depth))
    ds.attrs["deep_water_kh"] = float(settings.deep_kh)
    a_inf = _added_mass_inf_from_results(inf_results, dofs)
    ds["added_mass_inf"] = xr.DataArray(
        a_inf,
        dims=("influenced_dof", "radiating_dof"),
        coords={"influenced_dof": dofs, "radiating_dof": dofs},
    )
    lid_mesh = multibody.lid_mesh
    return BemResult(
        dataset=ds,
        added_mass_inf=a_inf,
        n_panels=int(multibody.mesh.nb_faces),
        n_lid_panels=int(lid_mesh.nb_faces) if lid_mesh is not None else 0,
        solve_time_s=elapsed,
    )


def pressure_weights(body) -> tuple[list[str], Array]:
    """(DOF names, W) with W[k, f] = -(dof_k . n_f) area_f on the hull panels: force_k = W @ p
    (capytaine's FloatingBody.integrate_pressure as a matrix)."""
    from capytaine.bodies.dofs import AbstractDof

    fb = getattr(body, "as_FloatingBody", body)
    mesh = fb.mesh
    names = list(fb.dofs)
    w = np.zeros((len(names), mesh.nb_faces))
    for k, name in enumerate(names):
        dof = fb.dofs[name]
        motion = dof.evaluate_motion(mesh) if isinstance(dof, AbstractDof) else np.asarray(dof)
        w[k] = -np.sum(motion * mesh.faces_normals, axis=1) * mesh.faces_areas
    return names, w


def solve_batched(engine, problems, weights: tuple[list[str], Array]) -> list:
    """Solve problems sharing body, frequency and depth at once: capytaine's indirect method
    (K sigma = bc, phi = S sigma, p = i omega rho phi, F = -int p n.dof), with every right-hand
    side in one LU back-substitution and one matrix product (BLAS 3) instead of one per problem.
    Returns capytaine result objects, as BEMSolver.solve would."""
    from scipy.linalg import lu_factor, lu_solve

    p0 = problems[0]
    body = p0.body
    mesh = body.mesh_including_lid
    gf = dict(free_surface=p0.free_surface, water_depth=p0.water_depth, wavenumber=p0.wavenumber)
    s_mat, k_mat = engine.build_matrices(
        mesh, mesh, **gf, adjoint_double_layer=True, diagonal_term_in_double_layer=True
    )
    if not (isinstance(s_mat, np.ndarray) and isinstance(k_mat, np.ndarray)):
        raise RuntimeError("solve_batched needs dense influence matrices (no mesh symmetry)")
    rhs = np.column_stack([np.asarray(p.boundary_condition) for p in problems]).astype(complex)
    sigma = lu_solve(lu_factor(k_mat, check_finite=False), rhs, check_finite=False)
    pressure = 1j * p0.omega * p0.rho * (s_mat @ sigma)
    names, w = weights
    forces = w @ pressure[body.hull_mask]
    return [
        p.make_results_container({n: forces[k, j] for k, n in enumerate(names)})
        for j, p in enumerate(problems)
    ]


def _added_mass_inf_from_results(results, dofs: list[str]) -> Array:
    index = {d: k for k, d in enumerate(dofs)}
    a_inf = np.zeros((len(dofs), len(dofs)))
    for r in results:
        j = index[r.radiating_dof]
        for name, value in r.added_mass.items():
            a_inf[index[name], j] = float(np.real(value))
    return a_inf


REGENERATE = "hexsim hydro-db --resolution {resolution} --out {out}"


def _hull_solve(multibody, refs: Array, settings: BemSettings, *, use_cache: bool,
                progress: bool) -> BemResult:  # fmt: skip
    """``solve_bem`` of ``multibody``, or its result from the per-hull cache (designs that differ
    only in what the solve does not see share one solve: ``hydro_cache.hull_key``)."""
    from hydro_fmu.bem import cache as hydro_cache

    key = hydro_cache.hull_key(multibody, refs, settings.as_dict()) if use_cache else ""
    ds = hydro_cache.load_hull(key) if use_cache else None
    if ds is not None:
        dofs = dof_names()
        a_inf = ds["added_mass_inf"].sel(influenced_dof=dofs, radiating_dof=dofs).values
        lid_mesh = multibody.lid_mesh
        return BemResult(
            dataset=ds,
            added_mass_inf=np.asarray(a_inf, dtype=float),
            n_panels=int(multibody.mesh.nb_faces),
            n_lid_panels=int(lid_mesh.nb_faces) if lid_mesh is not None else 0,
            solve_time_s=float(ds.attrs.get("solve_time_s", "nan")),
        )
    result = solve_bem(multibody, settings, progress=progress)
    result.dataset.attrs["solve_time_s"] = f"{result.solve_time_s:.1f}"
    if use_cache:
        hydro_cache.store_hull(key, result.dataset)
    return result


def build_hydro_database(
    design=None,
    resolution: str = "default",
    settings: BemSettings | None = None,
    *,
    use_cache: bool = True,
    progress: bool = False,
    check_stability: bool = True,
) -> HydroDatabase:
    """The hydro database of ``design`` (default: the baseline), from the cache when unchanged.

    Meshes (hydro_fmu.design.meshes at ``resolution``), mass allocation (hydro_fmu.design.mass) and
    the exact
    hydrostatics (hydro_fmu.design.hydrostatics) come from the platform model; the BEM is solved
    here.
    ``hydrostatic_stiffness`` is capytaine's per-body matrix about each reference point with the
    body's own mass and cog; ``generalized_stiffness`` the 9x9 C = -dQ/dq of the whole system.
    A design whose minimum GM over random flap orientations is negative is refused before the
    solve (hydro_fmu.design.stability.require_stable), unless ``check_stability`` is False.
    """
    import capytaine

    from hydro_fmu.bem import cache as hydro_cache
    from hydro_fmu.design import hydrostatics, mass, meshes
    from hydro_fmu.design import platform as design_mod
    from hydro_fmu.design.geometry import build_geometry

    d = design_mod.baseline() if design is None else design
    if resolution not in RESOLUTIONS:
        raise HexsimInputError("resolution", f"one of {RESOLUTIONS}, got {resolution!r}")
    settings = default_settings(resolution) if settings is None else settings
    settings.validate()
    toml = design_mod.design_to_toml(d)
    key = hydro_cache.cache_key(toml, resolution, settings.as_dict())
    if use_cache:
        cached = hydro_cache.load(key)
        if cached is not None:
            return cached
    if check_stability:
        from hydro_fmu.design.stability import require_stable

        require_stable(d)
    geo = build_geometry(d)
    props = mass.allocate(d)
    refs = np.asarray(meshes.reference_points(d), dtype=float)
    hull_meshes = meshes.submerged_meshes(d, resolution=resolution)
    mb = make_multibody(hull_meshes, refs, lid=settings.lid, lid_depth=settings.lid_depth)
    result = _hull_solve(mb, refs, settings, use_cache=use_cache, progress=progress)
    k24 = capytaine_hydrostatic_stiffness(mb, props.mass, props.cog, rho=settings.rho, g=settings.g)
    volumes = np.array([float(b.mesh.volume) for b in mb.bodies])
    cobs = np.array([np.asarray(b.mesh.center_of_buoyancy, dtype=float) for b in mb.bodies])
    attrs = {
        "cache_key": key,
        "resolution": resolution,
        "capytaine_version": capytaine.__version__,
        "settings": json.dumps(settings.as_dict(), default=str),
        "regenerate": REGENERATE.format(resolution=resolution, out="FILE.h5"),
    }
    db = database_from_result(
        result,
        settings,
        reference_points=refs,
        hinge_axes=np.asarray(geo.hinge_axes, dtype=float),
        hydrostatic_stiffness=k24,
        mass_matrices=props.mass_matrices(),
        design_toml=toml,
        attrs=attrs,
    )
    db.displaced_volumes = volumes
    db.centers_of_buoyancy = cobs
    db.generalized_stiffness = np.asarray(
        hydrostatics.linear_stiffness(d, mass_props=props), dtype=float
    )
    if use_cache:
        hydro_cache.store(key, db, result.dataset)
    return db
