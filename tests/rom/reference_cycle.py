"""An independent reference implementation of the compressor cycle of docs/rom.md.

Plain Python + scipy's LSODA (rtol 1e-9; Radau selectable) of the documented equations,
sharing no code with ``rom._kernels`` (nor with rom.flow, rom.properties, rom.kinematics or
rom.events). The LSODA ``OdeSolver`` is stepped here exactly as ``solve_ivp`` steps it, but
the events are watched on the accepted step ends and located by Brent's method on the step's
dense output with a fallback to the step end: ``solve_ivp``'s own root finder raises when
LSODA's interpolant does not reproduce the sign change of the step ends (seen with a
plenum). It reads the plain fields of a ``rom.cycle.CycleInputs`` (geometry, speed, fluid
name, rating-point pressures and temperatures, mode tables, flow tables, contact and option
scalars) and computes everything else itself:

* crank-slider volume ``V = V_c + A_p s(theta)``, ``s = r(1 - cos) + l(1 - sqrt(1 - (r/l)^2
  sin^2))`` and its derivative (docs/rom.md "Equations");
* cylinder mass and internal energy ``dm/dt = mdot_s - mdot_d - mdot_leak``, ``dU/dt = mdot_s
  h_f,s - mdot_d h_f,d - mdot_leak h_f,leak - p dV/dt + Q_wall``, the state ``(rho, u)`` evaluated
  by CoolProp (HEOS, ``DmassUmass_INPUTS``) at every call, not through the project's tables;
* valve flow: the isentropic compressible orifice with choking, both directions, from the
  upstream static (= stagnation) state to the downstream pressure through ``A_ef(x)``
  (``kappa = cp/cv`` of the inlet state, as docs/rom.md assumes), evaluated in the
  cancellation-free form ``pr^(2/k) - pr^((k+1)/k) = pr^((k+1)/k) expm1(((1-k)/k) ln pr)``;
* valves: N modes ``q_i'' + 2 zeta_i w_i q_i' + w_i^2 q_i = dp0 A_fe(x) gamma_i / A_port +
  (lambda - F_preload) phi_i``, ``x = sum phi_i q_i``; ``A_ef`` and ``A_fe`` by
  ``scipy.interpolate.PchipInterpolator`` of the flow table, clamped to its range;
* contact (INTERFACES.md "Contact"): seat and stop crossings as located events;
  impact ``dq_i' = -(1 + e) v phi_i / sum phi^2``, rest below ``contact_rest_speed_m_s``, held
  by the multiplier ``lambda`` until it changes sign (a terminal event);
* wall heat (Adair et al. 1972): ``Nu = 0.053 Re^0.8 Pr^0.6``, ``Re = rho w_g D_h^2 / mu``,
  ``D_h = 6 V / A_wall``, ``A_wall = 2 A_p + pi D V / A_p`` (head, piston crown and the wetted
  liner), ``w_g = 2 omega`` on the suction stroke (0 <= theta < 180 deg) and ``omega`` otherwise,
  ``mu, k, cp`` of the cylinder gas from CoolProp;
* piston leakage ``mdot = rho pi D g^3 (p - p_s) / (12 mu L_p)`` to the shell at ``p_s``
  (``rho``, ``h`` of the upstream side: the cylinder, or the shell gas at the inlet state);
* ideal valves: while open, the cylinder pressure is held at the boundary pressure; the mass
  flow follows from ``dp = 0`` written with CoolProp's ``(d rho / d h)_p``; the suction valve
  opens when ``p`` falls to ``p_s`` and closes at BDC, the discharge valve opens at ``p_d`` and
  closes at TDC;
* plenums: ``L/A dmdot/dt = dp - K mdot |mdot| / (2 rho A^2)`` between the plenum and the fixed
  boundary, the plenum a mass and energy balance;
* gas flowing back through the discharge valve (no discharge plenum) has the mean enthalpy of
  the gas discharged in the previous revolution (docs/rom.md "Integration"); with a discharge
  plenum the boundary's back state is the ideal-gas isentropic estimate the model prescribes,
  ``h_in + cp_in T_in ((p_d/p_s)^((k-1)/k) - 1)``.

It is slow (CoolProp flashes in a Python right-hand side): a revolution takes about a second.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from CoolProp import CoolProp as CP
from scipy.integrate import LSODA, Radau
from scipy.interpolate import PchipInterpolator
from scipy.optimize import brentq

BTU_PER_WH = 3.412142
FREE, SEAT, STOP, IDEAL_CLOSED, IDEAL_OPEN = "free", "seat", "stop", "ideal_closed", "ideal_open"

# quadrature slots (appended to the state)
QUADS = ("work", "heat", "ms_fwd", "ms_back", "md_fwd", "md_back", "hs", "hd", "hd_fwd",
         "mleak", "hleak", "mline_s", "mline_d")
QI = {name: i for i, name in enumerate(QUADS)}


class Gas:
    """Cylinder gas: CoolProp HEOS called directly ('real'), or the documented ideal gas."""

    def __init__(self, kind: str, fluid: str, p_in: float, t_in: float):
        if kind not in ("real", "ideal"):
            raise NotImplementedError(f"reference gas model {kind!r}")
        self.kind = kind
        self.st = CP.AbstractState("HEOS", fluid)
        self.st.update(CP.PT_INPUTS, p_in, t_in)
        st = self.st
        self.r = CP.PropsSI("GAS_CONSTANT", fluid) / CP.PropsSI("MOLARMASS", fluid)
        self.cp_in = st.cpmass()
        self.mu_in, self.k_in = st.viscosity(), st.conductivity()
        if kind == "real":
            self.kappa = st.cpmass() / st.cvmass()
            self.rho_in, self.u_in, self.h_in = st.rhomass(), st.umass(), st.hmass()
        else:  # docs/rom.md: p = rho R T, u = cv T with R and cp of the inlet state
            self.cv = self.cp_in - self.r
            self.kappa = self.cp_in / self.cv
            self.rho_in = p_in / (self.r * t_in)
            self.u_in, self.h_in = self.cv * t_in, self.cp_in * t_in

    def state(self, rho, u, transport=False):
        """(p, T) or (p, T, mu, k, cp) at density and specific internal energy."""
        if self.kind == "ideal":
            t = u / self.cv
            p = rho * self.r * t
            return (p, t, self.mu_in, self.k_in, self.cp_in) if transport else (p, t)
        self.st.update(CP.DmassUmass_INPUTS, rho, u)
        p, t = self.st.p(), self.st.T()
        if transport:
            return p, t, self.st.viscosity(), self.st.conductivity(), self.st.cpmass()
        return p, t

    def drho_dh_p(self, rho, u):
        """(d rho / d h) at constant p (ideal-valve constraint)."""
        if self.kind == "ideal":
            return -rho / (u + self.r * u / self.cv)
        self.st.update(CP.DmassUmass_INPUTS, rho, u)
        return self.st.first_partial_deriv(CP.iDmass, CP.iHmass, CP.iP)

    def rho_ph(self, p, h):
        if self.kind == "ideal":
            return p / (self.r * h / self.cp_in)
        self.st.update(CP.HmassP_INPUTS, h, p)
        return self.st.rhomass()

    def h_ps(self, p, s_ref_pt):
        st = self.st
        st.update(CP.PT_INPUTS, *s_ref_pt)
        s = st.smass()
        st.update(CP.PSmass_INPUTS, p, s)
        return st.hmass()


def orifice(area, p0, rho0, p1, kappa):
    """Isentropic compressible orifice mass flow from stagnation (p0, rho0) to p1 (>= 0),
    choked below the critical pressure ratio (e.g. Anderson, Modern Compressible Flow, ch. 5)."""
    if area <= 0.0 or p0 <= p1:
        return 0.0
    crit = (2.0 / (kappa + 1.0)) ** (kappa / (kappa - 1.0))
    ln_pr = max(math.log1p((p1 - p0) / p0), math.log(crit))
    b = (kappa + 1.0) / kappa
    # pr^(2/k) - pr^((k+1)/k) = pr^b (pr^((1-k)/k) - 1), without cancellation
    diff = math.exp(b * ln_pr) * math.expm1((1.0 - kappa) / kappa * ln_pr)
    psi2 = 2.0 * kappa / (kappa - 1.0) * diff
    return area * math.sqrt(p0 * rho0 * psi2)


@dataclass
class Valve:
    """The plain valve data of a rom.valve.ValveModel, read field by field."""

    omega: np.ndarray
    zeta: np.ndarray
    phi: np.ndarray
    gamma: np.ndarray
    a_port: float
    a_leak: float
    stop: float | None
    e_seat: float
    e_stop: float
    preload: float
    v_rest: float
    aef: PchipInterpolator
    afe: PchipInterpolator
    x_max: float

    @classmethod
    def of(cls, vm):
        if vm.stiction:
            raise NotImplementedError("reference: squeeze-film stiction")
        lift = np.asarray(vm.flow.lift_m, float)
        d = vm.port_diameter_m
        return cls(
            omega=np.array([2 * math.pi * m.frequency_hz for m in vm.modes]),
            zeta=np.array([m.damping_ratio for m in vm.modes]),
            phi=np.array([m.phi_port for m in vm.modes]),
            gamma=np.array([m.gamma_port for m in vm.modes]),
            a_port=math.pi * d * d / 4, a_leak=math.pi * d * vm.leakage_gap_m,
            stop=vm.stop_lift_m, e_seat=vm.seat_restitution, e_stop=vm.stop_restitution,
            preload=vm.preload_n, v_rest=vm.contact_rest_speed_m_s,
            aef=PchipInterpolator(lift, np.asarray(vm.flow.effective_flow_area_m2, float)),
            afe=PchipInterpolator(lift, np.asarray(vm.flow.effective_force_area_m2, float)),
            x_max=float(lift[-1]))

    @property
    def n(self):
        return self.phi.size

    def areas(self, x):
        xc = min(max(x, 0.0), self.x_max)
        return float(self.aef(xc)) + self.a_leak, float(self.afe(xc))


@dataclass
class RefResult:
    theta_deg: np.ndarray
    pressure_pa: np.ndarray
    temperature_k: np.ndarray
    suction_lift_m: np.ndarray
    discharge_lift_m: np.ndarray
    suction_mass_flow_kg_s: np.ndarray
    discharge_mass_flow_kg_s: np.ndarray
    quadratures: dict
    figures: dict
    events: list          # (theta_deg, valve 0/1, kind, speed)
    cycles: int
    fine_theta_deg: np.ndarray = field(repr=False, default=None)
    fine_lift: tuple = field(repr=False, default=None)
    fine_held: tuple = field(repr=False, default=None)


class ReferenceCycle:
    """The cycle of docs/rom.md, integrated by LSODA; ``run()`` to a periodic state."""

    def __init__(self, inputs, *, rtol=1e-9, method="LSODA", max_step_deg=0.5):
        if inputs.suction_pressure_trace is not None or inputs.discharge_pressure_trace is not None:
            raise NotImplementedError("reference: pressure traces")
        if (inputs.suction_prescribed_lift_m is not None
                or inputs.discharge_prescribed_lift_m is not None):
            raise NotImplementedError("reference: prescribed lifts")
        self.inp = inputs
        self.rtol, self.method = rtol, method
        kin = inputs.kinematics
        self.bore, self.stroke, self.rod = kin.bore_m, kin.stroke_m, kin.connecting_rod_m
        self.vc = kin.clearance_volume_m3
        self.ap = math.pi * self.bore**2 / 4
        self.omega = 2 * math.pi * inputs.speed_hz
        self.period = 1.0 / inputs.speed_hz
        r = inputs.gas.rating
        self.ps, self.pd, self.t_in = r.suction_pressure_pa, r.discharge_pressure_pa, \
            r.inlet_temperature_k
        self.gas = Gas(inputs.gas.kind, inputs.gas.fluid, self.ps, self.t_in)
        self.valves = (Valve.of(inputs.suction), Valve.of(inputs.discharge))
        self.ideal = inputs.ideal_valves
        self.heat = inputs.heat_transfer
        self.t_wall = inputs.wall_temperature_k
        self.gap, self.lp = inputs.piston_gap_m, inputs.piston_length_m
        self.plenums = (inputs.suction_plenum, inputs.discharge_plenum)
        # boundary back state of the discharge side
        k = self.gas.kappa
        self.h_d_guess = self.gas.h_in + self.gas.cp_in * self.t_in * (
            (self.pd / self.ps) ** ((k - 1) / k) - 1)
        if inputs.discharge_plenum is None:
            self.h_back = self.gas.h_ps(self.pd, (self.ps, self.t_in)) if \
                self.gas.kind == "real" else self.h_d_guess
        else:
            self.h_back = self.h_d_guess
        self.rho_back = self.gas.rho_ph(self.pd, self.h_back)
        # layout
        ns, nd = self.valves[0].n, self.valves[1].n
        self.o = (2, 2 + 2 * ns)
        self.op = 2 + 2 * ns + 2 * nd
        self.oq = self.op + 6
        self.ny = self.oq + len(QUADS)
        m_typ = self.gas.rho_in * (self.vc + self.ap * self.stroke)
        h_typ = abs(self.gas.h_in)
        scale = np.full(self.ny, m_typ * h_typ)   # absolute scales, times rtol = atol
        scale[0] = m_typ
        for v, o in zip(self.valves, self.o, strict=True):
            x_ref = v.stop or 1e-3
            scale[o:o + v.n] = x_ref / v.phi
            scale[o + v.n:o + 2 * v.n] = x_ref * v.omega / v.phi
        for kk, pl in enumerate(self.plenums):
            b = self.op + 3 * kk
            if pl is not None:
                scale[b] = self.gas.rho_in * pl.volume_m3
                scale[b + 1] = scale[b] * h_typ
            scale[b + 2] = m_typ * inputs.speed_hz
        for name in ("ms_fwd", "ms_back", "md_fwd", "md_back", "mleak", "mline_s", "mline_d"):
            scale[self.oq + QI[name]] = m_typ
        scale[self.oq + QI["work"]] = scale[self.oq + QI["heat"]] = \
            self.ps * self.ap * self.stroke
        self.scale = scale
        self.max_step = math.radians(max_step_deg) / self.omega

    # -- kinematics ------------------------------------------------------------------------
    def volume(self, t):
        th = self.omega * t
        r, rod = self.stroke / 2, self.rod
        lam = r / rod
        root = math.sqrt(1 - (lam * math.sin(th)) ** 2)
        s = r * (1 - math.cos(th)) + rod * (1 - root)
        dsdth = r * math.sin(th) * (1 + lam * math.cos(th) / root)
        return self.vc + self.ap * s, self.ap * dsdth * self.omega

    # -- right-hand side -------------------------------------------------------------------
    def rhs(self, t, y, modes, out=None):
        g = self.gas
        v, vdot = self.volume(t)
        m, big_u = y[0], y[1]
        rho, u = m / v, big_u / m
        p, temp, mu, kc, cp = g.state(rho, u, transport=True)
        h = u + p / rho
        dy = np.zeros(self.ny)
        # beyond the valves
        sides = []
        for kk, pl in enumerate(self.plenums):
            if pl is None:
                sides.append((self.ps, g.rho_in, g.h_in) if kk == 0 else
                             (self.pd, self.rho_back, self.h_back))
            else:
                b = self.op + 3 * kk
                rp, up = y[b] / pl.volume_m3, y[b + 1] / y[b]
                pp = g.state(rp, up)[0]
                sides.append((pp, rp, up + pp / rp))
        # wall heat (Adair et al. 1972)
        qdot = 0.0
        if self.heat:
            area = 2 * self.ap + math.pi * self.bore * v / self.ap
            dh = 6 * v / area
            wg = 2 * self.omega if (self.omega * t) % (2 * math.pi) < math.pi else self.omega
            re = rho * wg * dh * dh / mu
            hc = 0.053 * kc / dh * re**0.8 * (cp * mu / kc) ** 0.6
            qdot = hc * area * (self.t_wall - temp)
        # piston leakage to the shell at p_s
        mleak = hleak = 0.0
        if self.gap > 0:
            cond = math.pi * self.bore * self.gap**3 / (12 * mu * self.lp)
            if p > self.ps:
                mleak = rho * cond * (p - self.ps)
                hleak = mleak * h
            else:
                mleak = g.rho_in * cond * (p - self.ps)
                hleak = mleak * g.h_in
        # valves
        mf, hf, force, xs = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]
        for kk, vl in enumerate(self.valves):
            o = self.o[kk]
            x = float(vl.phi @ y[o:o + vl.n])
            xs[kk] = x
            if kk == 0:
                up, dn = sides[0], (p, rho, h)
            else:
                up, dn = (p, rho, h), sides[1]
            if modes[kk] in (IDEAL_OPEN, IDEAL_CLOSED):
                continue
            aef, afe = vl.areas(x)
            if up[0] >= dn[0]:
                mk = orifice(aef, up[0], up[1], dn[0], g.kappa)
                hk = mk * up[2]
            else:
                mk = -orifice(aef, dn[0], dn[1], up[0], g.kappa)
                hk = mk * dn[2]
            mf[kk], hf[kk] = mk, hk
            force[kk] = (up[0] - dn[0]) * afe
        if modes[0] == IDEAL_OPEN or modes[1] == IDEAL_OPEN:
            a = g.drho_dh_p(rho, u) / rho
            extra = a * (qdot - (hleak - mleak * h))
            if modes[0] == IDEAL_OPEN:
                h_in = sides[0][2]
                mf[0] = (rho * vdot + mleak + extra) / (1 - a * (h_in - h))
                hf[0] = mf[0] * h_in
            if modes[1] == IDEAL_OPEN:
                mf[1] = -rho * vdot - mleak - extra
                hf[1] = mf[1] * h
        dy[0] = mf[0] - mf[1] - mleak
        dy[1] = hf[0] - hf[1] - hleak - p * vdot + qdot
        lams = [0.0, 0.0]
        for kk, vl in enumerate(self.valves):
            o, n = self.o[kk], vl.n
            if modes[kk] in (IDEAL_OPEN, IDEAL_CLOSED):
                continue
            q, qd = y[o:o + n], y[o + n:o + 2 * n]
            f0 = force[kk] * vl.gamma / vl.a_port - vl.preload * vl.phi
            acc = f0 - 2 * vl.zeta * vl.omega * qd - vl.omega**2 * q
            if modes[kk] in (SEAT, STOP):
                lams[kk] = -float(vl.phi @ acc) / float(vl.phi @ vl.phi)
                acc = acc + lams[kk] * vl.phi
            dy[o:o + n] = qd
            dy[o + n:o + 2 * n] = acc
        for kk, pl in enumerate(self.plenums):
            if pl is None:
                continue
            b = self.op + 3 * kk
            area = math.pi * pl.line_diameter_m**2 / 4
            ml = y[b + 2]
            if kk == 0:
                dpl = self.ps - sides[0][0]
                rl, hl = (g.rho_in, g.h_in) if ml >= 0 else (sides[0][1], sides[0][2])
                dy[b], dy[b + 1] = ml - mf[0], ml * hl - hf[0]
            else:
                dpl = sides[1][0] - self.pd
                rl, hl = (sides[1][1], sides[1][2]) if ml >= 0 else (self.rho_back, self.h_back)
                dy[b], dy[b + 1] = mf[1] - ml, hf[1] - ml * hl
            dy[b + 2] = area / pl.line_length_m * (
                dpl - pl.loss_coefficient * ml * abs(ml) / (2 * rl * area * area))
            dy[self.oq + QI["mline_s" if kk == 0 else "mline_d"]] = ml
        q0 = self.oq
        dy[q0 + QI["work"]] = -p * vdot
        dy[q0 + QI["heat"]] = qdot
        dy[q0 + QI["ms_fwd"]], dy[q0 + QI["ms_back"]] = max(mf[0], 0.0), max(-mf[0], 0.0)
        dy[q0 + QI["md_fwd"]], dy[q0 + QI["md_back"]] = max(mf[1], 0.0), max(-mf[1], 0.0)
        dy[q0 + QI["hs"]], dy[q0 + QI["hd"]] = hf[0], hf[1]
        dy[q0 + QI["hd_fwd"]] = max(hf[1], 0.0) if mf[1] > 0 else 0.0
        dy[q0 + QI["mleak"]], dy[q0 + QI["hleak"]] = mleak, hleak
        if out is not None:
            out.update(p=p, T=temp, x=xs, mdot=mf, lam=lams, vdot=vdot,
                       p_up=sides[0][0], p_dn=sides[1][0])
        return dy

    def aux(self, t, y, modes):
        out = {}
        self.rhs(t, y, modes, out)
        return out

    # -- events ----------------------------------------------------------------------------
    def _events(self, modes):
        evs, tags = [], []
        for kk, vl in enumerate(self.valves):
            o, n = self.o[kk], vl.n
            md = modes[kk]
            if md == FREE:
                evs.append(lambda t, y, o=o, n=n, vl=vl: float(vl.phi @ y[o:o + n]))
                tags.append((kk, "seat"))
                if vl.stop is not None:
                    evs.append(lambda t, y, o=o, n=n, vl=vl: vl.stop - float(vl.phi @ y[o:o + n]))
                    tags.append((kk, "stop"))
            elif md in (SEAT, STOP):
                sign = 1.0 if md == SEAT else -1.0
                evs.append(lambda t, y, kk=kk, s=sign: s * self.aux(t, y, modes)["lam"][kk])
                tags.append((kk, "release"))
            elif md == IDEAL_CLOSED:
                if kk == 0:
                    evs.append(lambda t, y: (a := self.aux(t, y, modes))["p"] - a["p_up"])
                else:
                    evs.append(lambda t, y: (a := self.aux(t, y, modes))["p_dn"] - a["p"])
                tags.append((kk, "ideal_open"))
            elif md == IDEAL_OPEN and kk == 0:
                evs.append(lambda t, y: self.volume(t)[1])
                tags.append((kk, "ideal_close"))
        for ev in evs:
            ev.terminal = True
            ev.direction = -1
        return evs, tags

    def _apply(self, t, y, modes, kk, what, log):
        vl = self.valves[kk]
        o, n = self.o[kk], vl.n
        modes = list(modes)
        if what in ("seat", "stop"):
            target = 0.0 if what == "seat" else vl.stop
            e = vl.e_seat if what == "seat" else vl.e_stop
            x = float(vl.phi @ y[o:o + n])
            v = float(vl.phi @ y[o + n:o + 2 * n])
            s2 = float(vl.phi @ vl.phi)
            rest = abs(v) < vl.v_rest
            if rest:
                e = 0.0
            y[o:o + n] += (target - x) * vl.phi / s2
            y[o + n:o + 2 * n] += -(1 + e) * v * vl.phi / s2
            log.append((t, kk, what + ("_rest" if rest else ""), abs(v)))
            if rest:
                modes[kk] = SEAT if what == "seat" else STOP
                # held, but the multiplier already pulls: release at once
                lam = self.aux(t, y, modes)["lam"][kk]
                if (lam <= 0 and what == "seat") or (lam >= 0 and what == "stop"):
                    modes[kk] = FREE
        elif what == "release":
            log.append((t, kk, "release_" + ("seat" if modes[kk] == SEAT else "stop"), 0.0))
            modes[kk] = FREE
        elif what == "ideal_open":
            modes[kk] = IDEAL_OPEN
        elif what == "ideal_close":
            modes[kk] = IDEAL_CLOSED
        return y, tuple(modes)

    # -- one revolution --------------------------------------------------------------------
    def revolution(self, y0, modes):
        """Integrate [0, T); returns end state, modes, segments (t0, t1, sol, modes), log."""
        y = y0.copy()
        y[self.oq:] = 0.0
        if modes[1] == IDEAL_OPEN:
            modes = (modes[0], IDEAL_CLOSED)
        t, t_end = 0.0, self.period
        segs, log = [], []
        # split at BDC: the wall-heat velocity w_g jumps there
        stops = [0.5 * self.period, self.period]
        while t < t_end * (1 - 1e-14):
            t_stop = next(s for s in stops if s > t * (1 + 1e-14) + 1e-300)
            evs, tags = self._events(modes)
            t1, y, j, steps = self._segment(t, t_stop, y, modes, evs,
                                            leaving=[self._leaving(y, kk, w) for kk, w in tags])
            segs.extend((ta, tb, d, modes) for ta, tb, d in steps)
            if j is not None:
                kk, what = tags[j]
                y, modes = self._apply(t1, y, modes, kk, what, log)
            t = t1
        return y, modes, segs, log

    def _leaving(self, y, kk, what) -> bool:
        """Is free valve kk moving off the contact of its event ``what`` (just bounced)?"""
        if what not in ("seat", "stop"):
            return False
        vl, o = self.valves[kk], self.o[kk]
        v = float(vl.phi @ y[o + vl.n:o + 2 * vl.n])
        return v > 0 if what == "seat" else v < 0

    def _segment(self, t0, t1, y0, modes, evs, leaving=None):
        """Step the LSODA solver (scipy's OdeSolver, as solve_ivp would) from t0 to t1,
        watching the event functions g (fire when g goes from > 0 to <= 0) on the accepted
        step ends and locating the first crossing by Brent's method on the step's dense
        output. Returns (t_end, y_end, event index or None, [(t_a, t_b, dense)])."""
        cls = {"LSODA": LSODA, "Radau": Radau}[self.method]
        solver = cls(lambda tt, yy: self.rhs(tt, yy, modes), t0, y0, t1, rtol=self.rtol,
                     atol=self.rtol * self.scale, max_step=self.max_step)
        g_old = [ev(t0, y0) for ev in evs]
        # a reed that has just bounced starts on its contact (g = 0, or a rounding below
        # it) moving off it: its next arrival is a crossing from 0 to below 0, which may
        # come within the first step (a rebound slower than a few mm/s under the closing
        # pressure); without this the arrival was missed and the reed fell through the seat
        # (x = -7 cm at TDC in the two-mode case at 322.5 K). A released reed (at rest on
        # the contact) keeps the plain rule.
        rebound = [bool(c) and g <= 0 for c, g in zip(leaving or [False] * len(evs), g_old,
                                                        strict=True)]
        g_old = [0.0 if r else g for r, g in zip(rebound, g_old, strict=True)]
        steps = []
        while solver.status == "running":
            solver.step()
            if solver.status == "failed":
                raise RuntimeError(f"reference: the integrator failed at t = {solver.t}")
            ta, tb, yb = solver.t_old, solver.t, solver.y
            dense = solver.dense_output()
            g_new = [ev(tb, yb) for ev in evs]
            hits = []
            for j, ev in enumerate(evs):
                if (g_old[j] > 0 and g_new[j] <= 0) or (g_old[j] == 0 and g_new[j] < 0):
                    def gj(tt, ev=ev, tb=tb, yb=yb, dense=dense):
                        return ev(tt, yb if tt >= tb else dense(tt))
                    te, lo = tb, ta
                    if g_old[j] == 0:   # the hop after a bounce: its top on the dense output
                        inner = [tt for tt in np.linspace(ta, tb, 65)[1:-1] if gj(tt) > 0]
                        lo = inner[-1] if inner else ta
                        te = tb if inner else ta   # too short to see: at once (as rom does)
                    if gj(lo) > 0:  # bracketed on the dense output
                        te = brentq(gj, lo, tb, xtol=1e-15 * self.period, rtol=1e-15)
                        if gj(te) > 0:  # take the side past the crossing
                            te = min(tb, te + 1e-15 * self.period)
                    hits.append((te, j))
            if hits:
                te, j = min(hits)
                ye = yb.copy() if te >= tb else dense(te).copy()
                steps.append((ta, te, dense))
                return te, ye, j, steps
            steps.append((ta, tb, dense))
            g_old = g_new
        return t1, solver.y.copy(), None, steps

    def initial_state(self):
        g = self.gas
        y = np.zeros(self.ny)
        h2 = self.gas.h_ps(self.pd, (self.ps, self.t_in)) if g.kind == "real" else self.h_d_guess
        rho2 = g.rho_ph(self.pd, h2)
        y[0] = rho2 * self.vc
        y[1] = y[0] * (h2 - self.pd / rho2)
        for kk, pl in enumerate(self.plenums):
            if pl is None:
                continue
            b = self.op + 3 * kk
            rp, hp = (g.rho_in, g.h_in) if kk == 0 else (rho2, h2)
            y[b] = rp * pl.volume_m3
            y[b + 1] = y[b] * (hp - (self.ps if kk == 0 else self.pd) / rp)
            y[b + 2] = g.rho_in * self.ap * self.stroke / self.period
        modes = (IDEAL_CLOSED, IDEAL_CLOSED) if self.ideal else (SEAT, SEAT)
        return y, modes

    def run(self, *, periodic_tolerance=1e-6, max_cycles=300, warmup_rtol=1e-6,
            n_out=1440, n_fine=7200):
        """Revolutions to a periodic state. Warm-up revolutions at ``warmup_rtol`` (the
        periodic state does not depend on the path), then revolutions at ``rtol`` until the
        estimated distance to the periodic state is below ``periodic_tolerance``: with the
        per-revolution change ``c_k`` of (p, T, m at TDC, mass per revolution, plenum mass and
        energy) decaying geometrically with ratio ``r = c_k / c_(k-1)``, the remaining
        distance is ``c_k r / (1 - r)`` (a slow plenum makes ``r`` close to 1, where a bare
        per-revolution change would stop far too early)."""
        y, modes = self.initial_state()
        self.history = []
        self._plenum_history = []
        cycle = 0
        target = self.rtol
        for phase_rtol, tol in ((warmup_rtol, 10 * periodic_tolerance),
                                (target, periodic_tolerance)):
            self.rtol = phase_rtol
            prev = prev_change = None
            k_phase = 0
            while True:
                cycle += 1
                k_phase += 1
                if cycle > max_cycles:
                    raise RuntimeError(f"reference: no periodic state after {max_cycles} "
                                       f"revolutions (changes {self.history[-3:]})")
                y_start = y.copy()
                a0 = self.aux(0.0, y_start, modes)
                y, modes, segs, log = self.revolution(y_start, modes)
                q = y[self.oq:]
                if self.plenums[1] is None and q[QI["md_fwd"]] > 0:
                    self.h_back = q[QI["hd_fwd"]] / q[QI["md_fwd"]]
                    self.rho_back = self.gas.rho_ph(self.pd, self.h_back)
                if k_phase <= 3 and phase_rtol == warmup_rtol:
                    y = self._reinitialise_plenums(y)
                else:
                    y = self._accelerate(y)
                now = [a0["p"], a0["T"], y_start[0], q[QI["md_fwd"]] - q[QI["md_back"]]]
                for kk, pl in enumerate(self.plenums):
                    if pl is not None:
                        now += [y_start[self.op + 3 * kk], y_start[self.op + 3 * kk + 1]]
                now = np.array(now)
                if prev is not None:
                    change = float(np.max(np.abs(now - prev) / np.abs(prev)))
                    self.history.append(change)
                    r = change / prev_change if prev_change else 1.0
                    est = change * r / (1 - r) if r < 0.99 else float("inf")
                    if k_phase >= 3 and change < tol and max(est, change) < tol:
                        break
                    prev_change = change
                prev = now
        self.rtol = target
        return self._result(segs, log, y, y_start, cycle, n_out, n_fine)

    def _accelerate(self, y):
        """Aitken extrapolation of the plenums' mass and energy (the slow thermal mode of a
        plenum that holds many revolutions' worth of gas): from three successive end states
        with increments d1, d2 and ratio r = d2.d1 / d1.d1, jump by d2 r / (1 - r); then let
        three plain revolutions pass. The convergence test is on plain revolutions."""
        idx = [self.op + 3 * kk + j for kk, pl in enumerate(self.plenums) if pl is not None
               for j in (0, 1)]
        if not idx:
            return y
        hist = self._plenum_history
        hist.append(y[idx] / self.scale[idx])
        if len(hist) < 3:
            return y
        d1, d2 = hist[-2] - hist[-3], hist[-1] - hist[-2]
        r = float(d2 @ d1 / (d1 @ d1)) if d1 @ d1 > 0 else 0.0
        if 0.3 < r < 0.995:
            y = y.copy()
            y[idx] += d2 * r / (1 - r) * self.scale[idx]
            hist.clear()
        else:
            del hist[0]
        return y

    def _reinitialise_plenums(self, y):
        """Warm-up only: set each plenum's specific enthalpy to the mean enthalpy that entered
        it over the last revolution (at its current pressure), which removes most of the
        slow thermal transient of a large plenum."""
        q = y[self.oq:]
        for kk, pl in enumerate(self.plenums):
            if pl is None:
                continue
            b = self.op + 3 * kk
            if kk == 1:
                m_in = q[QI["md_fwd"]] - q[QI["md_back"]]
                h_new = q[QI["hd"]] / m_in if m_in > 0 else None
            else:
                h_new = self.gas.h_in
            if h_new is None:
                continue
            rho = y[b] / pl.volume_m3
            p = self.gas.state(rho, y[b + 1] / y[b])[0]
            rho_new = self.gas.rho_ph(p, h_new)
            y[b] = rho_new * pl.volume_m3
            y[b + 1] = y[b] * (h_new - p / rho_new)
        return y

    def _sample(self, segs, times):
        ends = np.array([sg[1] for sg in segs])
        rows = []
        for t in times:
            k = min(int(np.searchsorted(ends, t)), len(segs) - 1)
            t0, t1, sol, modes = segs[k]
            yy = sol(min(max(t, t0), t1))
            a = self.aux(t, yy, modes)
            rows.append((a["p"], a["T"], a["x"][0], a["x"][1], a["mdot"][0], a["mdot"][1],
                         modes[0] in (SEAT,), modes[1] in (SEAT,)))
        return np.array(rows, dtype=float)

    def _result(self, segs, log, y_end, y_start, cycles, n_out, n_fine):
        inp = self.inp
        f = inp.speed_hz
        times = np.arange(n_out) * self.period / n_out
        s = self._sample(segs, times)
        fine_t = np.arange(n_fine) * self.period / n_fine
        sf = self._sample(segs, fine_t)
        q = {name: float(y_end[self.oq + i]) for name, i in QI.items()}
        q["du"] = float(y_end[1] - y_start[1])
        q["dm"] = float(y_end[0] - y_start[0])
        r = inp.gas.rating
        m_cycle = q["mline_d"] if self.plenums[1] is not None else q["md_fwd"] - q["md_back"]
        mdot = m_cycle * f
        w_ind = q["work"] * f
        electric = w_ind / inp.mechanical_efficiency / inp.motor_efficiency
        capacity = mdot * (r.suction_enthalpy_j_kg - r.liquid_enthalpy_j_kg)
        figures = {"mass_flow_kg_s": mdot, "indicated_power_w": w_ind,
                   "cooling_capacity_w": capacity,
                   "eer_btu_per_wh": BTU_PER_WH * capacity / electric,
                   "wall_heat_w": q["heat"] * f, "piston_leakage_kg_s": q["mleak"] * f}
        events = [(math.degrees(self.omega * t) % 360.0, kk, what, v) for t, kk, what, v in log]
        return RefResult(np.degrees(self.omega * times), s[:, 0], s[:, 1], s[:, 2], s[:, 3],
                         s[:, 4], s[:, 5], q, figures, events, cycles,
                         np.degrees(self.omega * fine_t), (sf[:, 2], sf[:, 3]),
                         (sf[:, 6] > 0, sf[:, 7] > 0))


def event_angles(theta_deg, lift, held=None, closed_fraction=1e-3, prominence=0.05):
    """Opening and closing angles by the INTERFACES.md "Events" rule, written afresh: on the
    window starting in the middle of the longest closed interval, the first opening, and the
    first seat arrival after the last peak whose prominence is >= 5 % of the peak lift."""
    x = np.maximum(np.asarray(lift, float), 0.0)
    n = x.size
    peak = x.max()
    closed = x <= closed_fraction * peak
    if held is not None:
        closed = closed | held
    # longest circular run of closed samples
    doubled = np.concatenate([closed, closed])
    best, best_start, run, start = 0, 0, 0, 0
    for i, c in enumerate(doubled):
        if c:
            if run == 0:
                start = i
            run += 1
            if run > best and run <= n:
                best, best_start = run, start
        else:
            run = 0
    w0 = (best_start + best // 2) % n
    xw, cw = np.roll(x, -w0), np.roll(closed, -w0)
    i_o = int(np.argmax(~cw))
    # peaks with their prominence (plain loops)
    last_big = int(np.argmax(xw))
    for i in range(1, n - 1):
        if xw[i] > xw[i - 1] and xw[i] >= xw[i + 1]:
            left = xw[:i + 1][::-1]
            lmin = xw[i]
            for val in left:
                if val > xw[i]:
                    break
                lmin = min(lmin, val)
            rmin = xw[i]
            for val in xw[i:]:
                if val > xw[i]:
                    break
                rmin = min(rmin, val)
            if xw[i] - max(lmin, rmin) >= prominence * peak:
                last_big = max(last_big, i)
    after = np.nonzero(cw[last_big:])[0]
    i_c = last_big + int(after[0]) if after.size else n - 1
    step = 360.0 / n
    return (theta_deg[0] + ((i_o + w0) % n) * step) % 360, \
        (theta_deg[0] + ((i_c + w0) % n) * step) % 360


def logged_event_angles(events, k, theta_deg, lift, held=None, closed_fraction=1e-3):
    """Opening and closing angles from the reference's located events (its own event search)
    and its fine trace (7200 points): the closing is the seat arrival nearest to the sampled
    rule's closing; the opening is where the lift, after the seat release nearest to the
    sampled opening, first exceeds 0.1 % of the peak, linearly interpolated on the fine
    trace (0.05 deg apart).

    Every logged seat arrival marks its nearest fine sample as closed before the sampled
    rule runs: a reed that bounces off the seat touches it for no sample at all (at 3.4 m/s
    it is 9 um off the seat 0.05 deg later), so without the mark the rule's "first seat
    arrival after the last prominent peak" skipped a bounce and took the next arrival (the
    plenum case's discharge reed: its arrival at 7.26 deg, then a hop of 3.4 % of the peak
    lift, below the 5 % prominence, and the next arrival at 9.34 deg)."""
    theta = np.asarray(theta_deg, float)
    marked = np.zeros(theta.size, bool) if held is None else np.array(held, bool)
    for a, kk, what, _v in events:
        if kk == k and what in ("seat", "seat_rest"):
            marked[int(np.argmin(np.abs((theta - a + 180.0) % 360.0 - 180.0)))] = True
    open_s, close_s = event_angles(theta, lift, marked)

    def nearest(angle, kinds):
        cands = [a for a, kk, what, _v in events if kk == k and what in kinds]
        if not cands:
            return None
        return min(cands, key=lambda a: abs((a - angle + 180.0) % 360.0 - 180.0))

    release = nearest(open_s, ("release_seat",))
    x = np.maximum(np.asarray(lift, float), 0.0)
    level = closed_fraction * x.max()
    rel = (np.asarray(theta_deg) - release) % 360.0
    order = np.argsort(rel)
    r, xs = rel[order], x[order]
    j = int(np.argmax(xs > level))
    a = r[j - 1] + (level - xs[j - 1]) / (xs[j] - xs[j - 1]) * (r[j] - r[j - 1])
    return (release + a) % 360.0, nearest(close_s, ("seat", "seat_rest"))
