"""The device FMU: any device file's bodies, joints and PTOs in waves (hydro_fmu.device.dynamics).

The device file and its database ship in the FMU's resources (``device.toml`` and the file it
names; ``device_radiation.npz``: the radiation fit made at build time). Variable names come from
the device: per generalized coordinate ``<coordinate>`` and ``<coordinate>_rate`` (m, rad; e.g.
``pto_position``), its start value ``<coordinate>_start``; per body its small displacement
``<body>_x, _y, _z, _roll, _pitch, _yaw`` (reference point; rotation vector); per PTO joint
``<joint>_force`` (its own, end stops excluded) and ``<joint>_power`` (absorbed),
``<joint>_stop_force`` (joints with end stops), parameters ``<joint>_damping`` (< 0: the device
file's), ``<joint>_stiffness`` and ``<joint>_set_position`` (``pto_mode`` 1, 2); per load point
the inputs ``<point>_Fx .. _Mz`` (global, about the point) and the outputs ``<point>_x .. _yaw``
and ``<point>_vx .. _wz``. The file's ``[fmu]`` table (``hydro_fmu.device.interface``) renames
any of them, splits a load point's inputs into several summed sources, publishes load points'
accelerations ``<point>_ax .. _alphaz`` and sets parameters' start values.
Waves: ``wave_kind`` 0 none / 1 regular / 2 JONSWAP (``wave_gamma`` 1: Pierson-Moskowitz,
``wave_seed``, ``wave_components``, ``wave_period_is_te``) / 3 spectrum CSV / 4 elevation CSV
(``wave_file``), ``wave_height``, ``wave_period``, ``wave_heading`` [rad], ``ramp_time``;
``internal_step``. ``pto_mode`` 0 the file's PTOs, 1 every PTO joint locked at
``<joint>_set_position`` (``<joint>_force`` the lock's), 2 held there by a PI with the file's
``held_gains``. ``end_stops`` false: the file's
end stops left out; ``drag`` false: its drag members left out; ``drag_ca`` their Morison inertia
correction (members with a ``volume``); ``<coordinate>_quadratic_drag`` c in -c u|u| (RK4 steps);
``radiation`` 0 the state-space fit, 1 every pair convolved (``[fmu] convolution_kernel``);
``database_file`` another database (``[fmu] database_device``: the device regenerated from it;
else under the file's bodies, checked). With ``joint_reactions`` true:
per joint the wrench it transmits to its child ``<joint>_reaction_Fx .. _Mz``
(``hydro_fmu.device.reactions``). ``hydrostatics`` 0 linear (default) / 1 nonlinear: buoyancy
and weight from the bodies' ``hydrostatics_mesh`` at the pose (``hydro_fmu.device.hydrostatics``;
every moving body with hydrodynamics needs one), RK4 steps with the exact statics once per
internal step / 2 the same, exact at every RK4 stage (today's hydro FMU's 1, 2).
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np

from hexsim_common.errors import HexsimInputError, check_finite_named, check_positive
from hexsim_common.fmi_slave import HexsimSlave
from hexsim_common.signals import ACCELERATION, LOAD, POSE, VELOCITY, names
from hydro_fmu.device.kinematics import FREE_DOFS

LOADS = names(LOAD)  # the suffixes of a point's signals: the contract's names
DEVICE_FILE = "device.toml"
RADIATION_FILE = "device_radiation.npz"
ROTATIONS = {*FREE_DOFS[3:], "angle"}  # coordinate DOFs in rad (the others in m)


def resource_dir(resources: str | None) -> Path:
    """The folder holding ``device.toml`` (the FMU's resources; at build time its staging)."""
    base = Path(resources or ".")
    return base if (base / DEVICE_FILE).exists() else base / "extra"


_CLASSES: dict[str, type] = {}


class HexsimDevice(HexsimSlave):
    description = "A WEC or floating device from a device file: bodies, joints, PTOs in waves"

    def __new__(cls, **kwargs):
        """An instance of a subclass per device file: HexsimSlave keeps each class's variable
        layout, and two device FMUs in one process share this module (pythonfmu imports the
        slave by its module name)."""
        import hashlib
        import tomllib

        path = resource_dir(kwargs.get("resources")) / DEVICE_FILE
        text = path.read_bytes() if path.exists() else b""
        key = hashlib.sha1(text).hexdigest()
        sub = _CLASSES.get(key)
        if sub is None:
            try:
                name = str(tomllib.loads(text.decode()).get("name", "device"))
            except (tomllib.TOMLDecodeError, UnicodeDecodeError):
                name = "device"  # __init__ reports the file's problems
            name = name if name.isidentifier() else "device"
            sub = _CLASSES[key] = type(name, (cls,), {})  # the FMU's model name
        return super().__new__(sub)

    # -- variables ------------------------------------------------------------------------------
    def _d(self, name: str, causality: str, start, unit: str, what: str, **kw) -> None:
        """Declare the device variable ``name`` under its published name (the file's [fmu])."""
        pub = self._fmu.name(name)
        self._pub[name] = pub
        if causality == "parameter" and name in self._fmu.parameters:
            start = type(start)(self._fmu.parameters[name])
            self._set_params.discard(name)
        prev = self._declared.get(pub)
        if prev is not None:  # one published parameter setting several device parameters
            if prev != (causality, unit, start) or causality != "parameter":
                raise HexsimInputError(f"device file {self._device.source} [fmu.names]",
                                       f"{pub!r} published for variables that are not "
                                       "parameters of one unit and start value")  # fmt: skip
            return
        self._declared[pub] = (causality, unit, start)
        self.declare(pub, causality, start, unit, what, **kw)

    def p(self, name: str):
        """The value of the device parameter ``name``."""
        return getattr(self, self._pub[name])

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        from hydro_fmu.device.file import load_device
        from hydro_fmu.device.kinematics import device_kinematics

        self._dir = resource_dir(self.resources)
        self._device = dev = load_device(self._dir / DEVICE_FILE)
        self._fmu = dev.fmu
        self._pub: dict[str, str] = {}
        self._declared: dict[str, tuple] = {}  # published name -> (causality, unit, start)
        self._set_params = set(self._fmu.parameters)
        kin = device_kinematics(dev, np.zeros((len(dev.bodies), 3)))  # names only
        d = self._d
        d("wave_kind", "parameter", 0, "", "0 none, 1 regular, 2 JONSWAP, 3 spectrum CSV, "
          "4 elevation CSV", kind="integer")  # fmt: skip
        d("wave_height", "parameter", 0.0, "m", "regular: height H; JONSWAP: Hm0")
        d("wave_period", "parameter", 0.0, "s", "regular: period T; JONSWAP: Tp (or Te)")
        d("wave_period_is_te", "parameter", False, "", "JONSWAP: wave_period is Te",
          kind="boolean")  # fmt: skip
        d("wave_gamma", "parameter", 3.3, "1", "JONSWAP peak factor (1: Pierson-Moskowitz)")
        d("wave_seed", "parameter", 1, "", "random seed of the irregular phases", kind="integer")
        d("wave_components", "parameter", 200, "", "irregular wave components", kind="integer")
        d("wave_file", "parameter", "", "", "CSV: f [Hz], S [m2/Hz] (kind 3) or t [s], eta [m] "
          "(kind 4)", kind="string")  # fmt: skip
        d("wave_heading", "parameter", 0.0, "rad", "direction the waves travel to, from +x ccw")
        d("ramp_time", "parameter", 20.0, "s", "cosine ramp of the waves")
        d("internal_step", "parameter", 0.1, "s", "fixed internal integration step")
        self._coords = kin.coordinate_names
        self._cu = {c: "rad" if c.rsplit("_", 1)[1] in ROTATIONS else "m" for c in self._coords}
        for c in self._coords:
            d(f"{c}_start", "parameter", 0.0, self._cu[c], f"initial value of {c}")
        self._ptos = [j for j in dev.joints if j.pto is not None and not j.pto.locked]
        self._stopped = [j for j in self._ptos if j.pto.end_stops is not None]
        for j in self._ptos:
            u, f = ("m", "N") if j.type == "prismatic" else ("rad", "N.m")
            d(f"{j.name}_damping", "parameter", -1.0, f"{f}.s/{u}",
              f"PTO damping of {j.name}; < 0: the device file's")  # fmt: skip
            d(f"{j.name}_stiffness", "parameter", float(j.pto.stiffness), f"{f}/{u}",
              f"PTO stiffness of {j.name}")  # fmt: skip
            d(f"{j.name}_set_position", "parameter", 0.0, u,
              f"held position of {j.name} (pto_mode 1, 2)")  # fmt: skip
        d("pto_mode", "parameter", 0, "", "0 the file's PTOs, 1 PTO joints locked, 2 held by PI",
          kind="integer")  # fmt: skip
        d("end_stops", "parameter", True, "", "the device file's end stops", kind="boolean")
        d("drag", "parameter", True, "", "the device file's Morison drag members", kind="boolean")
        d("drag_ca", "parameter", 0.0, "1", "Morison inertia correction Ca of the drag members "
          "with a volume (0: the BEM added mass alone)")  # fmt: skip
        for c in self._coords:
            rot = self._cu[c] == "rad"
            d(f"{c}_quadratic_drag", "parameter", 0.0, "N.m.s2" if rot else "N.s2/m2",
              f"quadratic drag -c u|u| on {c} (any > 0: RK4 steps)")  # fmt: skip
        d("radiation", "parameter", 0, "", "0 fitted state space, 1 convolution of K(t)",
          kind="integer")  # fmt: skip
        d("database_file", "parameter", "", "", "hydro database (BEMIO HDF5) of the device's "
          "bodies; empty: the device file's", kind="string")  # fmt: skip
        sources = self._fmu.sources([lp.name for lp in dev.load_points])
        self._sources = [pt for _, pt in sources]  # the load point of each source
        inputs = []
        for prefix, pt in sources:
            for sig in LOAD:
                d(f"{prefix}_{sig.name}", "input", 0.0, sig.unit, f"load {sig.name} at {pt}, "
                  "global")  # fmt: skip
                inputs.append(self._pub[f"{prefix}_{sig.name}"])
        self._inputs = inputs
        outputs: dict[str, list[str]] = {}

        def out(group: str, name: str, unit: str, what: str) -> None:
            d(name, "output", 0.0, unit, what)
            outputs.setdefault(group, []).append(self._pub[name])

        for c in self._coords:
            out("lin", c, self._cu[c], f"generalized coordinate {c}")
        for c in self._coords:
            out("lin", f"{c}_rate", self._cu[c] + "/s", f"rate of {c}")
        for b in dev.bodies:
            for sig in POSE:
                out("lin", f"{b.name}_{sig.name}", sig.unit, f"{b.name} displacement "
                    f"{sig.name} (reference point)")  # fmt: skip
        for lp in dev.load_points:
            for sig in POSE:
                out("lin", f"{lp.name}_{sig.name}", sig.unit, f"{lp.name} displacement {sig.name}")
            for sig in VELOCITY:
                out("lin", f"{lp.name}_{sig.name}", sig.unit, f"{lp.name} velocity {sig.name}")
        force_unit = {j.name: "N" if j.type == "prismatic" else "N.m" for j in self._ptos}
        for j in self._ptos:
            f = force_unit[j.name]
            out("force", f"{j.name}_force", f, f"PTO force/torque of {j.name} (stops excluded)")
            out("power", f"{j.name}_power", "W", f"absorbed PTO power of {j.name}")
        for j in self._stopped:
            out("stop", f"{j.name}_stop_force", force_unit[j.name],
                f"end-stop force of {j.name} (0 inside)")  # fmt: skip
        for pt in self._fmu.accelerations:
            for sig in ACCELERATION:
                out("acc", f"{pt}_{sig.name}", sig.unit, f"{pt} acceleration {sig.name}")
        out("eta", "wave_elevation", "m", "incident wave elevation at the origin")
        d("joint_reactions", "parameter", False, "", "compute <joint>_reaction_*", kind="boolean")
        d("hydrostatics", "parameter", 0, "", "0 linear, 1 nonlinear (hull meshes; exact once per "
          "internal step, linear about it within), 2 nonlinear (exact at every RK4 stage)",
          kind="integer")  # fmt: skip
        for j in dev.joints:
            for sig in LOAD:
                what = f"reaction {sig.name} of {j.name} on {j.child} (about the joint, global)"
                out("reaction", f"{j.name}_reaction_{sig.name}", sig.unit,
                    what + "; 0 unless joint_reactions")  # fmt: skip
        unknown = sorted(set(self._fmu.names) - set(self._pub)) + sorted(self._set_params)
        if unknown:
            raise HexsimInputError(f"device file {dev.source} [fmu]",
                                   f"not variables of this device: {unknown}")  # fmt: skip
        self._in = self.real_block(self._inputs)
        self._vr = {g: self.value_references(n) for g, n in outputs.items()}
        self._dyn = None

    # -- set-up ---------------------------------------------------------------------------------
    def _database_device(self):
        """The device of the FMU parameter ``database_file`` (empty: the device file's): the
        file's ``[fmu] database_device`` generator's device of that database, or the file's
        bodies over it; a database that does not fit them is refused, naming the file."""
        name = str(self.p("database_file"))
        if not name:
            return copy.deepcopy(self._device)
        path, where = Path(name), self._pub["database_file"]
        if not path.is_file():
            raise HexsimInputError(where, f"hydro database not found: {path}")
        from hydro_fmu.device.file import FORMATS

        own = self._device
        try:
            if self._fmu.database_device == "platform":
                from hydro_fmu.device.database import read_bemio_database
                from hydro_fmu.device.platform import platform_device

                hulls = int(self.p("hydrostatics")) != 0  # today's exact statics: its prisms
                dev = platform_device(read_bemio_database(path), path, fmu_interface=True,
                                      hulls=hulls)  # fmt: skip
                dev.fmu = own.fmu
            else:
                dev = copy.deepcopy(own)
                dev.database_file = path
                dev.database_format = FORMATS.get(path.suffix.lower(), "bemio")
        except Exception as exc:  # noqa: BLE001 - any failure: the file does not fit
            raise self._misfit(path, exc) from None

        def shape(d):
            stops = [j.name for j in d.joints if j.pto is not None and j.pto.end_stops]
            joints = [(j.name, j.type) for j in d.joints]
            return [b.name for b in d.bodies], joints, [p.name for p in d.load_points], stops

        if shape(dev) != shape(own):
            raise HexsimInputError(where, f"{path}: its device {shape(dev)} is not that of "
                                   f"device file {own.source} {shape(own)}")  # fmt: skip
        return dev

    def _misfit(self, path, exc: Exception) -> HexsimInputError:
        return HexsimInputError(self._pub["database_file"], f"{path} does not fit the bodies of "
                                f"device file {self._device.source}: {exc}")  # fmt: skip

    def _device_now(self):
        """The device (``_database_device``) with the PTO parameters applied (a copy)."""
        from hydro_fmu.device.file import WAVE_PERIOD

        dev = self._database_device()
        mode = int(self.p("pto_mode"))
        if mode not in (0, 1, 2):
            raise HexsimInputError(self._pub["pto_mode"], f"must be 0, 1 or 2, got {mode}")
        period = float(self.p("wave_period"))
        for j in dev.joints:
            if j.pto is None or j.pto.locked:
                continue
            p, name = j.pto, j.name
            damping = self.p(f"{name}_damping")
            if damping >= 0:
                p.damping = float(damping)
            elif p.damping == "optimal" and p.optimal_period == WAVE_PERIOD:
                if period > 0:
                    p.optimal_period = period
                elif int(self.p("wave_kind")) != 0:
                    raise HexsimInputError(self._pub["wave_period"], "needed for the optimal "
                                           f"PTO damping of {name}")  # fmt: skip
                else:
                    p.damping = 0.0  # no waves, no period: no damping
            p.stiffness = float(self.p(f"{name}_stiffness"))
            if not self.p("end_stops"):
                p.end_stops = None
            held = float(self.p(f"{name}_set_position"))
            if mode == 1:  # locked where they start (DeviceDynamics locked): no end stops
                p.end_stops = None
            if mode == 2:
                if p.held_gains is None:
                    raise HexsimInputError(self._pub["pto_mode"], f"2 needs held_gains of joint "
                                           f"{name} in the device file")  # fmt: skip
                p.held, p.held_by, p.held_position = True, "pi", held
        return dev

    def _waves(self, db):
        from hydro_fmu.timedomain.waves import make_waves

        kind = int(self.p("wave_kind"))
        if kind not in (0, 1, 2, 3, 4):
            raise HexsimInputError(self._pub["wave_kind"], f"0 .. 4, got {kind}")
        band = None if kind == 2 and self._fmu.jonswap_band == "peak" else (
            float(db.omega[0]), float(db.omega[-1]))  # fmt: skip
        p = self.p
        return make_waves(
            kind, p("wave_height"), p("wave_period"), p("wave_heading"), p("wave_gamma"),
            int(p("wave_seed")), p("ramp_time"), int(p("wave_components")),
            bool(p("wave_period_is_te")), str(p("wave_file")), w_range=band,
        )  # fmt: skip

    def initialize(self) -> None:
        from hydro_fmu.device.build import radiation_key
        from hydro_fmu.device.dynamics import DeviceDynamics
        from hydro_fmu.device.model import build_device_model
        from hydro_fmu.timedomain.radiation import RadiationModel

        check_positive(self._pub["internal_step"], self.p("internal_step"))
        dev = self._device_now()
        try:
            model = build_device_model(dev)  # the bodies against the database
        except Exception as exc:  # noqa: BLE001 - with another database: it does not fit
            if not self.p("database_file"):
                raise
            raise self._misfit(dev.database_file, exc) from None
        waves = self._waves(model.db)
        rad = None
        cache = self._dir / RADIATION_FILE
        conv = int(self.p("radiation"))
        if conv not in (0, 1):
            raise HexsimInputError(self._pub["radiation"], f"must be 0 or 1, got {conv}")
        matched = self._fmu.convolution_kernel == "matched"
        if cache.exists() and (not conv or matched):  # the build-time fit (None if for another)
            rad = RadiationModel.load(cache, key=radiation_key(dev.database_file))
        react = [j.name for j in dev.joints] if self.p("joint_reactions") else []
        hs = int(self.p("hydrostatics"))
        if hs not in (0, 1, 2):
            raise HexsimInputError(self._pub["hydrostatics"], f"must be 0, 1 or 2, got {hs}")
        check_positive(self._pub["drag_ca"], self.p("drag_ca"), allow_zero=True)
        for c in self._coords:
            check_positive(self._pub[f"{c}_quadratic_drag"], self.p(f"{c}_quadratic_drag"),
                           allow_zero=True)  # fmt: skip
        pto_index = [model.kin.joint_coordinates(j.name).start for j in self._ptos]
        locked = pto_index if int(self.p("pto_mode")) == 1 else []
        try:
            dyn = self._dyn = DeviceDynamics(
                model, waves, self.p("internal_step"), radiation=rad, reactions=react,
                hydrostatics=("linear", "nonlinear", "nonlinear")[hs], locked=locked,
                statics_update="stage" if hs == 2 else "step",
                drag_ca=self.p("drag_ca"), force_convolution=bool(conv),
                matched_kernel=matched,
                quadratic_drag=[self.p(f"{c}_quadratic_drag") for c in self._coords],
            )  # fmt: skip
        except HexsimInputError as exc:
            if not hs or "hydrostatics_mesh" not in str(exc):
                raise
            where = f"device file {self._device.source}"
            raise HexsimInputError(self._pub["hydrostatics"],
                                   f"{hs} needs the hull meshes of {where}: {exc}") from None
        if not self.p("drag"):
            dyn.drag = None
        dyn.X[: model.n_q] = [self.p(f"{c}_start") for c in self._coords]
        for j, i in zip(self._ptos, locked, strict=False):  # locked at their set positions
            dyn.X[i], dyn.X[model.n_q + i] = self.p(f"{j.name}_set_position"), 0.0
        rows = [np.eye(2 * model.n_q), np.hstack([dyn.body_maps, np.zeros_like(dyn.body_maps)])]
        for m in dyn.load_maps.values():
            rows.append(np.block([[m, np.zeros_like(m)], [np.zeros_like(m), m]]))
        self._lin = np.ascontiguousarray(np.vstack(rows))
        acc = [dyn.load_maps[pt] for pt in self._fmu.accelerations]
        self._acc = np.vstack(acc) if acc else None
        if [p.name for p in dyn.ptos] != [j.name for j in self._ptos]:
            raise RuntimeError("the model's PTO channels are not the device file's PTO joints")
        channel = {p.name: p.index for p in dyn.ptos}
        self._pto_rate = np.array([dyn.n + p.index for p in dyn.ptos], dtype=np.intp)
        self._stop_idx = np.array([channel[j.name] for j in self._stopped], dtype=np.intp)
        dyn.track_acceleration = self._acc is not None or bool(locked)
        if dyn.track_acceleration:
            dyn.update_acceleration(None)
        self._publish()

    # -- stepping -------------------------------------------------------------------------------
    def _loads(self) -> dict:
        f = self._in
        if not math.isfinite(np.add.reduce(f)):
            check_finite_named(self._inputs, f.tolist())
        loads: dict = {}
        for k, pt in enumerate(self._sources):
            w = f[6 * k : 6 * k + 6]
            loads[pt] = w if pt not in loads else loads[pt] + w
        return loads

    def step(self, t: float, dt: float) -> None:
        self._dyn.step(t, dt, self._loads())
        self._publish()

    def _publish(self) -> None:
        dyn, rv, vr = self._dyn, self.real_values, self._vr
        rv[vr["lin"]] = self._lin @ dyn.X[: 2 * dyn.n]
        if self._ptos:  # every PTO joint has its channel; locked (pto_mode 1): the lock's force
            own = dyn.lock_reaction() if dyn.locked.size else dyn.pto_own_force()
            rv[vr["force"]] = own
            rv[vr["power"]] = -own * dyn.X[self._pto_rate]  # as dyn.pto_power()
        if self._stopped:
            rv[vr["stop"]] = dyn.stop_force()[self._stop_idx] if dyn.in_contact() else 0.0
        if self._acc is not None:
            rv[vr["acc"]] = self._acc @ dyn.acc
        rv[vr["eta"]] = dyn.eta
        if dyn.reactions:
            rv[vr["reaction"]] = np.concatenate([dyn.reaction(j) for j in dyn.reactions])

    def get_state(self):
        return {} if self._dyn is None else self._dyn.get_state()

    def set_state(self, state):
        if state and self._dyn is not None:
            self._dyn.set_state(state)
            self._publish()
