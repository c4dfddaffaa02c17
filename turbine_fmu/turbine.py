"""The turbine model as plain Python: wind, rotor aerodynamics from tables, drivetrain, controller,
aerodynamic loads at the platform reference point and tower-base loads.

Frames as in the interface contract: global frame z up, x surge; platform pose (x, y, z, roll,
pitch, yaw) with R = Rz(yaw) Ry(pitch) Rx(roll); loads (Fx, Fy, Fz, Mx, My, Mz) in the global frame
about the platform reference point at its current position.

Modelling choices (documented, simple on purpose):

- rigid rotor and drivetrain, J dOmega/dt = Q_aero - Ng Q_gen, J = rotor + Ng^2 generator;
- aerodynamics from Cp(TSR, pitch), Ct(TSR, pitch) at the rotor-effective wind normal to the rotor
  disc relative to the moving hub (the apparent wind includes the hub velocity from the platform's
  velocity and rotation); rotor plane orientation (tilt 5 deg, platform pitch, yaw) enters through
  that normal component;
- the loads sent to the platform are aerodynamic only: thrust along the shaft at the rotor apex,
  the shaft torque Ng Q_gen about the shaft (what the nacelle feels through the generator; the
  rotor's own spin-up stays inside this FMU) and the tower's drag at its centre of pressure
  (``turbine_fmu.parked.tower_drag_area``, ``spec.tower_drag_coefficient``); no weights;
- above the tables' pitch range (35 deg) or below their TSR range the rotor is parked or idling:
  thrust and torque from the no-induction tables of ``turbine_fmu.parked``;
- supervisory control (``turbine_fmu.supervisor``) above the operating controller: cut-in,
  cut-out, over-speed trip, shutdowns, parking with the rotor brake, start-up;
- the tower-base section carries the aero loads plus the weight and the inertia (from the platform
  accelerations) of the RNA and the tower (point masses at their centres of gravity, the tower's
  rotational inertia as a uniform rod), plus the flexible tower's own dynamics
  (``turbine_fmu.tower_dynamics``: three bending modes fore-aft and side-side driven by the
  platform's motion and the aero loads; ``rigid_tower=True`` leaves them out); von Mises stress
  from axial + bending + shear + torsion at the base section (tube of the given diameter and
  wall).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from dataclasses import field as dc_field

from hexsim_common.errors import check_finite_named
from hexsim_common.signals import inputs_of, names
from turbine_fmu.controller import BuiltinController, ControllerParams
from turbine_fmu.parked import ParkedRotor, tower_drag_area
from turbine_fmu.spec import TurbineSpec
from turbine_fmu.supervisor import FEATHER, PRODUCING, STARTING, Supervisor, SupervisorParams
from turbine_fmu.tables import RotorTables
from turbine_fmu.tower_dynamics import TowerDynamics, tube_modes
from turbine_fmu.wind import WindField, step_value

G = 9.81
_BLADE_R = (0.5, 0.7, 0.9)  # sample radii / R for the rotor-effective wind
_TWO_PI = 2 * math.pi
_TWO_PI_3 = 2 * math.pi / 3
_FOUR_PI_3 = 2 * _TWO_PI_3  # = 2 * (2 pi / 3), as the blade loop's k * _TWO_PI_3 gave


@dataclass
class WindSetup:
    """Wind source. kind: 0 steady, 1 turbulent field, 2 field from file, 3 steps."""

    kind: int = 0
    speed: float = 11.4
    direction: float = 0.0
    shear: float = 0.0
    ref_height: float = 90.0
    field: WindField | None = None
    steps: list[tuple[float, float]] = dc_field(default_factory=list)


class Turbine:
    """Turbine state and one communication step (all scalars, no numpy in the step)."""

    inputs = list(names(inputs_of("turbine")))  # pose, velocity, acceleration (the contract)

    def __init__(
        self,
        tables: RotorTables,
        spec: TurbineSpec | None = None,
        wind: WindSetup | None = None,
        params: ControllerParams | None = None,
        controller=None,
        supervisor: SupervisorParams | None = None,
        parked: ParkedRotor | None = None,
        rigid_tower: bool = False,
    ):
        self.spec = s = spec or TurbineSpec()
        self.tables = tables
        self.wind = wind or WindSetup()
        self.builtin = BuiltinController(tables, s, params)
        self.controller = controller  # external (DISCON) controller, or None for the built-in
        self.area = math.pi * s.rotor_radius**2
        self.J = s.drivetrain_inertia
        self.ng = s.gearbox_ratio
        sec = s.tower_section(s.tower_base_diameter, s.tower_base_thickness)
        self.sec_area, self.sec_mod, self.sec_polar = sec["area"], sec["modulus"], sec["polar"]
        self.tower_len = s.tower_top - s.tower_base
        self.tower_rot_inertia = s.tower_mass * self.tower_len**2 / 12
        self.tower_dyn = (
            None if rigid_tower else TowerDynamics(tube_modes(s), tube_modes(s, side_side=True))
        )
        self._tower_h = 0.0  # the step the tower modes advance by at the next evaluation [s]
        self.hub_b = s.hub_body
        self.shaft_b = s.shaft_axis_body
        st, ct = math.sin(s.shaft_tilt), math.cos(s.shaft_tilt)
        self.up_b = (st, 0.0, ct)  # in the rotor plane, blade up at azimuth 0
        wd = self.wind.direction
        self.wind_dir = (math.cos(wd), math.sin(wd))
        self._constants()
        self._step_dt = None
        self.u = [0.0] * 18
        self.t = 0.0
        self.azimuth = 0.0
        v0 = self._free_wind_scalar(0.0)
        om, beta = self.builtin.steady_guess(max(v0, 0.0))
        self.rotor_speed = om
        self.pitch = beta
        self.builtin.reset(max(v0, 0.0))
        self.parked = parked or ParkedRotor()
        self.supervisor = Supervisor(supervisor or SupervisorParams(), max(v0, 0.0))
        self.gen_torque = self.builtin.torque
        if not self.supervisor.operating:  # parked or idling at t = 0: feathered, at rest
            self.rotor_speed = 0.0
            self.pitch = FEATHER
            self.builtin.reset(max(v0, 0.0), rotor_speed=0.0)
            self.builtin.torque = self.builtin.i_vs = self.gen_torque = 0.0
        if self.controller is not None:
            self.controller.reset(max(v0, 0.0), om, beta, self.gen_torque)
        self.evaluate()

    # -- wind -----------------------------------------------------------------------------------
    def _free_wind_scalar(self, t: float) -> float:
        w = self.wind
        if w.kind == 3:
            return step_value(w.steps, t)
        if w.kind in (1, 2) and w.field is not None:
            fa, fb, a = w.field.frame_weights(t)
            return w.field.sample(fa, fb, a, 0.0, w.ref_height)
        return w.speed

    def set_inputs(self, values) -> None:
        """Set the 18 kinematic inputs (pose, velocities, accelerations), checked finite."""
        u = list(values)
        if not math.isfinite(sum(u)):  # a finite sum means every value is finite
            check_finite_named(self.inputs, u)
        self.u = u

    # -- one step -------------------------------------------------------------------------------
    def step(self, dt: float) -> None:
        """Advance from t to t + dt with the inputs held, then evaluate the outputs at t + dt."""
        if dt != self._step_dt:
            self._step_dt = dt
            self._n_sub = max(1, int(math.ceil(dt / 0.0200001)))
        n = self._n_sub
        h = dt / n
        ng, J = self.ng, self.J
        sup = self.supervisor
        for _ in range(n):
            om = self.rotor_speed
            wg = om * ng
            state = sup.update(self.t, h, self.wind_hub, om)
            if state == PRODUCING:
                if self.controller is None:
                    tq, beta = self.builtin.step(h, wg, self.wind_eff, self.hub_fa_velocity)
                else:
                    tq, beta = self.controller.step(
                        self.t, h, wg, self.wind_eff, self.pitch_rate, self.pitch,
                        self.gen_torque, self.wind_hub,
                    )  # fmt: skip
            else:
                tq, beta = self._supervised(h, wg)
            self.gen_torque, self.pitch = tq, beta
            acc = (self.q_aero - ng * tq) / J
            om = om + h * acc
            if sup.braked:  # brake torque against the motion; holds the rotor once stopped
                db = h * sup.p.brake_torque / J
                om = om - db if om > db else 0.0
            if om < 0.0:  # as max(om, 0.0): a NaN stays NaN (caught by the FMU's check)
                om = 0.0
            self.rotor_speed = om
            self.azimuth = (self.azimuth + h * om) % _TWO_PI
            self.t += h
            self._tower_h = h
            if n > 1:
                self.evaluate()
        if n == 1:
            self.evaluate()

    def _supervised(self, h: float, wg: float) -> tuple[float, float]:
        """Torque and pitch commands outside production (shutdown, parked, idling, start-up)."""
        sup, b = self.supervisor, self.builtin
        law = float(b.torque_law(wg))
        if sup.state == STARTING:
            wind = sup.mean30.mean
            om_op, sup.target = b.steady_guess(wind)
            if abs(self.pitch - sup.target) < 1e-9 and self.rotor_speed >= 0.95 * om_op:
                sup._event(self.t, PRODUCING, f"started: rotor {self.rotor_speed:.3f} rad/s")
                b.reset(wind, rotor_speed=self.rotor_speed)
                b.pitch = b.i_pc = self.pitch
                b.torque = b.i_vs = 0.0
                return b.step(h, wg, self.wind_eff, self.hub_fa_velocity)
        tq, beta = sup.command(h, self.pitch, self.gen_torque, wg, law, b.p.max_torque_rate)
        sup.after_command(self.t + h, beta)
        return tq, beta

    def _constants(self) -> None:
        """Per-step constants from the spec (the same expressions as written out in the step)."""
        s = self.spec
        self._rho_a = 0.5 * s.rho_air * self.area
        self._radius = s.rotor_radius
        self._efficiency = s.generator_efficiency
        self._blade_d = tuple(rr * s.rotor_radius for rr in _BLADE_R)
        den = 0.0
        for _ in range(3):
            for rr in _BLADE_R:
                den += rr
        self._blade_den = den
        zb = s.tower_base
        self._tb_points = ((s.rna_mass, s.rna_cog, s.rna_cog - zb),
                           (s.tower_mass, s.tower_cog, s.tower_cog - zb))  # fmt: skip
        self._half_diam = s.tower_base_diameter / 2
        area, zcp = tower_drag_area(s.tower_base_diameter, s.tower_top_diameter,
                                    s.tower_top - s.tower_base)  # fmt: skip
        self._tower_cda = 0.5 * s.rho_air * s.tower_drag_coefficient * area  # x U^2 = drag
        self._tower_cp = zcp  # above the tower base
        self._drag_z = s.tower_base + zcp  # the centre of pressure on the body z axis
        hb2 = self.hub_b[2]
        self._hub_over_base = hb2 - s.tower_base  # the hub above the tower base, tower top
        self._hub_over_top = hb2 - s.tower_top
        self._max_pitch_bem = float(self.tables.grid_pitch[-1])
        self._min_tsr_bem = float(self.tables.grid_tsr[0])

    def evaluate(self) -> None:
        """Wind, aerodynamics and loads for the current state and inputs."""
        x, y, z, roll, pitch, yaw, vx, vy, vz, wx, wy, wz, _, _, _, _, _, _ = self.u
        cr, sr = math.cos(roll), math.sin(roll)
        cp_, sp = math.cos(pitch), math.sin(pitch)
        cy, sy = math.cos(yaw), math.sin(yaw)
        # R = Rz Ry Rx
        r00, r01, r02 = cy * cp_, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
        r10, r11, r12 = sy * cp_, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
        r20, r21, r22 = -sp, cp_ * sr, cp_ * cr
        self.R = R = (r00, r01, r02, r10, r11, r12, r20, r21, r22)
        hb0, hb1, hb2 = self.hub_b
        hx = r00 * hb0 + r01 * hb1 + r02 * hb2
        hy = r10 * hb0 + r11 * hb1 + r12 * hb2
        hz = r20 * hb0 + r21 * hb1 + r22 * hb2
        sb0, sb1, sb2 = self.shaft_b
        nx = r00 * sb0 + r01 * sb1 + r02 * sb2
        ny = r10 * sb0 + r11 * sb1 + r12 * sb2
        nz = r20 * sb0 + r21 * sb1 + r22 * sb2
        # hub velocity v + w x r
        hvx = vx + wy * hz - wz * hy
        hvy = vy + wz * hx - wx * hz
        hvz = vz + wx * hy - wy * hx
        px, py, pz = x + hx, y + hy, z + hz  # hub position
        w = self.wind
        dcx, dcy = self.wind_dir
        if w.kind in (1, 2) and w.field is not None:
            f = w.field
            lat_h = -dcy * px + dcx * py
            ub0, _, ub2 = self.up_b
            ux = r00 * ub0 + r02 * ub2
            uy = r10 * ub0 + r12 * ub2
            uz = r20 * ub0 + r22 * ub2
            # side vector: body y
            lat_up = -dcy * ux + dcx * uy
            lat_side = -dcy * r01 + dcx * r11
            # the hub, then 3 blades x 3 radii: one call to the field's sampler
            d1, d2, d3 = self._blade_d
            az = self.azimuth
            c, sn = math.cos(az), math.sin(az)
            l0, z0 = c * lat_up + sn * lat_side, c * uz + sn * r21
            psi = az + _TWO_PI_3
            c, sn = math.cos(psi), math.sin(psi)
            l1, z1 = c * lat_up + sn * lat_side, c * uz + sn * r21
            psi = az + _FOUR_PI_3
            c, sn = math.cos(psi), math.sin(psi)
            l2, z2 = c * lat_up + sn * lat_side, c * uz + sn * r21
            u0, u1, u2, u3, u4, u5, u6, u7, u8, u9 = f.sample_at(
                self.t,
                (lat_h, lat_h + d1 * l0, lat_h + d2 * l0, lat_h + d3 * l0, lat_h + d1 * l1,
                 lat_h + d2 * l1, lat_h + d3 * l1, lat_h + d1 * l2, lat_h + d2 * l2,
                 lat_h + d3 * l2),
                (pz, pz + d1 * z0, pz + d2 * z0, pz + d3 * z0, pz + d1 * z1, pz + d2 * z1,
                 pz + d3 * z1, pz + d1 * z2, pz + d2 * z2, pz + d3 * z2),
            )  # fmt: skip
            self.wind_hub = wind_hub = u0
            r1, r2, r3 = _BLADE_R  # the rotor-effective wind: the mean of r u^3, blade by blade
            num = 0.0 + r1 * u1 * u1 * u1
            num = num + r2 * u2 * u2 * u2 + r3 * u3 * u3 * u3
            num = num + r1 * u4 * u4 * u4 + r2 * u5 * u5 * u5 + r3 * u6 * u6 * u6
            num = num + r1 * u7 * u7 * u7 + r2 * u8 * u8 * u8 + r3 * u9 * u9 * u9
            m = num / self._blade_den
            u_eff = m ** (1 / 3) if m > 0 else 0.0
        else:
            u0 = step_value(w.steps, self.t) if w.kind == 3 else w.speed
            if w.shear != 0.0 and pz > 0:
                u0 *= (pz / w.ref_height) ** w.shear
            self.wind_hub = wind_hub = u_eff = u0
        # apparent wind normal to the rotor
        vn = (u_eff * dcx - hvx) * nx + (u_eff * dcy - hvy) * ny + (-hvz) * nz
        self.wind_eff = vn
        om = self.rotor_speed
        rho_a = self._rho_a
        blade_pitch = self.pitch
        if vn > 0.1:
            tsr = om * self._radius / vn
            if blade_pitch <= self._max_pitch_bem and tsr >= self._min_tsr_bem:
                cpv, ctv = self.tables.lookup(tsr, blade_pitch)
                q = rho_a * vn * vn * vn * cpv / om if om > 1e-3 else 0.0
            else:  # parked / idling rotor (no induction)
                cqv, ctv = self.parked.lookup(tsr, blade_pitch)
                cpv = cqv * tsr
                q = rho_a * vn * vn * self._radius * cqv
            thrust = rho_a * vn * vn * ctv
        else:
            tsr = cpv = ctv = 0.0
            thrust = q = 0.0
        self.tsr, self.cp, self.ct = tsr, cpv, ctv
        self.thrust, self.q_aero = thrust, q
        self.power_aero = q * om
        ng = self.ng
        gt = self.gen_torque
        self.power_elec = self._efficiency * gt * (om * ng)
        # platform pitch rate in the body frame (R^T w)_y; the hub's fore-aft velocity along the
        # shaft (the floating feedback's input: MOST's tower-top velocity, ROSCO Fl_Mode 1)
        self.pitch_rate = r01 * wx + r11 * wy + r21 * wz
        self.hub_fa_velocity = hvx * nx + hvy * ny + hvz * nz
        # tower drag: the wind at hub height relative to the platform's velocity (uniform along
        # the tower), horizontal, at the centre of pressure on the tower axis
        zc = self._drag_z
        cx, cy, cz = r02 * zc, r12 * zc, r22 * zc
        ux = wind_hub * dcx - (vx + wy * cz - wz * cy)
        uy = wind_hub * dcy - (vy + wz * cx - wx * cz)
        k = self._tower_cda * math.hypot(ux, uy)
        dx, dy = k * ux, k * uy
        self.tower_drag = (dx, dy)
        # loads about the platform reference point, global frame
        q_shaft = ng * gt
        fx, fy, fz = thrust * nx, thrust * ny, thrust * nz
        self.loads = (
            fx + dx,
            fy + dy,
            fz,
            hy * fz - hz * fy + q_shaft * nx - cz * dy,
            hz * fx - hx * fz + q_shaft * ny + cz * dx,
            hx * fy - hy * fx + q_shaft * nz + cx * dy - cy * dx,
        )
        self._tower_base(thrust, q_shaft, R, dx, dy, vn)

    def _tower_base(self, thrust: float, q_shaft: float, R: tuple[float, ...], gdx: float,
                    gdy: float, vn: float) -> None:  # fmt: skip
        """Tower-base loads and stress; R, the tower drag (global) and the rotor-normal wind as
        :meth:`evaluate` found them."""
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
        _, _, _, _, _, _, _, _, _, wx, wy, wz, ax, ay, az, alx, aly, alz = self.u
        # to the body frame: R^T v
        gx, gy, gz = -G * r20, -G * r21, -G * r22
        abx = r00 * ax + r10 * ay + r20 * az
        aby = r01 * ax + r11 * ay + r21 * az
        abz = r02 * ax + r12 * ay + r22 * az
        obx = r00 * wx + r10 * wy + r20 * wz
        oby = r01 * wx + r11 * wy + r21 * wz
        obz = r02 * wx + r12 * wy + r22 * wz
        lbx = r00 * alx + r10 * aly + r20 * alz
        lby = r01 * alx + r11 * aly + r21 * alz
        # points on the tower axis at height zc: r = (0, 0, zc), arm d = zc - z_base;
        # a = a0 + alpha x r + w x (w x r), w x r = (oby zc, -obx zc, 0)
        (m1, zc1, d1), (m2, zc2, d2) = self._tb_points
        wxr_x, wxr_y = oby * zc1, -obx * zc1
        ex1 = m1 * (abx + lby * zc1 - obz * wxr_y - gx)
        ey1 = m1 * (aby - lbx * zc1 + obz * wxr_x - gy)
        ez1 = m1 * (abz + (obx * wxr_y - oby * wxr_x) - gz)
        wxr_x, wxr_y = oby * zc2, -obx * zc2
        ex2 = m2 * (abx + lby * zc2 - obz * wxr_y - gx)
        ey2 = m2 * (aby - lbx * zc2 + obz * wxr_x - gy)
        ez2 = m2 * (abz + (obx * wxr_y - oby * wxr_x) - gz)
        fx, fy, fz = ex1 + ex2, ey1 + ey2, ez1 + ez2
        jt = self.tower_rot_inertia
        mx = -d1 * ey1 - d2 * ey2 + jt * lbx
        my = d1 * ex1 + d2 * ex2 + jt * lby
        mz = 0.0
        # minus the aero loads on the RNA (body frame)
        sb0, sb1, sb2 = self.shaft_b
        hb0, hb1, _ = self.hub_b
        tx, ty, tz = thrust * sb0, thrust * sb1, thrust * sb2
        rx, ry, rz = hb0, hb1, self._hub_over_base
        fx -= tx
        fy -= ty
        fz -= tz
        mx -= ry * tz - rz * ty + q_shaft * sb0
        my -= rz * tx - rx * tz + q_shaft * sb1
        mz -= rx * ty - ry * tx + q_shaft * sb2
        # minus the tower drag (global -> body), arm from the base to the centre of pressure
        bdx, bdy, bdz = r00 * gdx + r10 * gdy, r01 * gdx + r11 * gdy, r02 * gdx + r12 * gdy
        a = self._tower_cp
        fx -= bdx
        fy -= bdy
        fz -= bdz
        mx += a * bdy
        my -= a * bdx
        td = self.tower_dyn
        if td is not None:  # the flexible tower: its modes' inertia and P-delta
            zb = self.spec.tower_base
            e1x, e1y = lby + obx * obz, -lbx + oby * obz  # e(z) = e0 + e1 z along the tower
            ebx, eby = ex1 / m1 - e1x * zc1 + e1x * zb, ey1 / m1 - e1y * zc1 + e1y * zb
            rzt = self._hub_over_top
            mfa = rzt * tx - rx * tz + q_shaft * sb1  # aero moment on the RNA about the top
            mss = ry * tz - rzt * ty + q_shaft * sb0
            c_aero = 2.0 * thrust / vn if vn > 0.1 and thrust > 0.0 else 0.0  # dT/dV at fixed Ct
            dmy, dmx = td.step_loads(self._tower_h, (ebx, e1x, tx, mfa, bdx, a, c_aero * sb0 * sb0,
                                     rzt), (eby, e1y, ty, -mss, bdy), ez1 / m1)  # fmt: skip
            self._tower_h = 0.0
            my += dmy
            mx += dmx
        bend = math.hypot(mx, my)
        self.tower_base_moment = bend
        self.tower_base_force = (fx, fy, fz)
        area, smod = self.sec_area, self.sec_mod
        sig = fz / area + bend / smod  # compression side (fz > 0: compression)
        sig2 = abs(fz / area - bend / smod)
        sig = abs(sig)
        if sig2 > sig:
            sig = sig2
        tau = 2.0 * math.hypot(fx, fy) / area + abs(mz) * self._half_diam / self.sec_polar
        self.tower_base_stress = math.sqrt(sig * sig + 3.0 * tau * tau)

    # -- state ----------------------------------------------------------------------------------
    def get_state(self) -> dict:
        st = {k: getattr(self, k) for k in ("t", "azimuth", "rotor_speed", "pitch", "gen_torque")}
        st["builtin"] = self.builtin.get_state()
        st["supervisor"] = self.supervisor.get_state()
        st["u"] = list(self.u)
        if self.tower_dyn is not None:
            st["tower_dyn"] = self.tower_dyn.get_state()
        return st

    def set_state(self, st: dict) -> None:
        st = dict(st)
        self.builtin.set_state(st.pop("builtin"))
        self.supervisor.set_state(st.pop("supervisor"))
        if "tower_dyn" in st and self.tower_dyn is not None:
            self.tower_dyn.set_state(st.pop("tower_dyn"))
        st.pop("tower_dyn", None)
        for k, v in st.items():
            setattr(self, k, v)
        self.evaluate()
