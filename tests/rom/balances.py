"""First-law and mass balances recomputed outside the kernel from the sampled states.

Used by tests/rom/test_balances.py. From a ``CycleResult`` (public fields only: crank angle,
pressure, temperature, valve mass flows, the final kernel state) the balance of the cylinder
over the converged revolution is written afresh (docs/rom.md "Equations"):

    Delta U = W + Q + int(mdot_s h_up,s) - int(mdot_d h_up,d) - int(mdot_leak h_up,leak)
    Delta m = int(mdot_s) - int(mdot_d) - int(mdot_leak)

* every stream enthalpy from CoolProp at the sampled upstream state: the cylinder-inlet gas
  ``h(p_s, T_in)`` for suction inflow, the cylinder ``h(p, T)`` for outflow, and for gas
  flowing back through the discharge valve the mean enthalpy of the gas discharged forward
  (docs/rom.md "Integration": the fixed point of the model's back state);
* ``W = -int p dV`` with ``dV/dtheta`` of the crank slider, ``Q`` the Adair correlation and
  ``mdot_leak`` the gap-flow formula, both evaluated at the sampled states with CoolProp
  transport properties (the kernel interpolates its tables);
* the integrands are resampled (periodic cubic spline through the samples, onto a grid
  shifted by half a sample) and integrated by the composite Simpson rule, which is not the
  kernel's quadrature (its Dormand-Prince steps integrate the same terms as ODE states);
* ``U`` and ``m`` at the start from CoolProp ``(p, T)`` at the first sample, at the end the
  kernel's final state.

``factors`` scale one stream's enthalpy (to show that a 2 % error is caught).
"""

from __future__ import annotations

import math

import numpy as np
from CoolProp import CoolProp as CP
from scipy.integrate import simpson
from scipy.interpolate import CubicSpline

STREAMS = ("suction_in", "suction_back", "discharge_out", "discharge_back", "leak")


def _resample(theta_rad, values, n_factor=2):
    """Periodic cubic spline through the samples, evaluated on a shifted, finer grid."""
    th = np.append(theta_rad, theta_rad[0] + 2 * np.pi)
    vals = np.append(values, values[0])
    spline = CubicSpline(th, vals, bc_type="periodic")
    n = theta_rad.size * n_factor
    grid = theta_rad[0] + (np.arange(n) + 0.5) * 2 * np.pi / n
    grid = np.concatenate([[theta_rad[0]], grid, [theta_rad[0] + 2 * np.pi]])
    return grid, spline(grid)


def _integral(theta_rad, values, omega):
    """Time integral over the revolution of a sampled periodic integrand."""
    grid, v = _resample(theta_rad, values)
    return float(simpson(v, x=grid)) / omega


def cylinder_balance(result, *, factors=None, mass_factors=None, fluid=None):
    """Energy and mass residuals of a converged revolution, relative to the work and to the
    mass per revolution; returns a dict with the terms. ``factors`` / ``mass_factors`` scale
    one stream's enthalpy / mass flow (keys of ``STREAMS``)."""
    factors = {**{s: 1.0 for s in STREAMS}, **(factors or {})}
    mf = {**{s: 1.0 for s in STREAMS}, **(mass_factors or {})}
    inp = result.inputs
    fluid = fluid or inp.gas.fluid
    rating = inp.gas.rating
    ps, t_in = rating.suction_pressure_pa, rating.inlet_temperature_k
    kin = inp.kinematics
    omega = 2 * np.pi * inp.speed_hz
    th = np.radians(result.theta_deg)
    p, temp = result.pressure_pa, result.temperature_k
    st = CP.AbstractState("HEOS", fluid)
    rho, h, mu, kc, cp = (np.empty_like(p) for _ in range(5))
    for i, (pi_, ti) in enumerate(zip(p, temp, strict=True)):
        st.update(CP.PT_INPUTS, pi_, ti)
        rho[i], h[i] = st.rhomass(), st.hmass()
        mu[i], kc[i], cp[i] = st.viscosity(), st.conductivity(), st.cpmass()
    st.update(CP.PT_INPUTS, ps, t_in)
    rho_in, h_in = st.rhomass(), st.hmass()
    # crank slider (docs/rom.md): V and dV/dtheta
    r, rod = kin.stroke_m / 2, kin.connecting_rod_m
    ap = math.pi * kin.bore_m**2 / 4
    lam = r / rod
    root = np.sqrt(1 - (lam * np.sin(th)) ** 2)
    vol = kin.clearance_volume_m3 + ap * (r * (1 - np.cos(th)) + rod * (1 - root))
    dvdth = ap * r * np.sin(th) * (1 + lam * np.cos(th) / root)
    work = _integral(th, -p * dvdth * omega, omega)
    # wall heat, Adair et al. (1972)
    heat = 0.0
    if inp.heat_transfer:
        area = 2 * ap + math.pi * kin.bore_m * vol / ap
        dh = 6 * vol / area
        wg = np.where(np.mod(th, 2 * np.pi) < np.pi, 2 * omega, omega)
        re = rho * wg * dh**2 / mu
        hc = 0.053 * kc / dh * re**0.8 * (cp * mu / kc) ** 0.6
        heat = _integral(th, hc * area * (inp.wall_temperature_k - temp), omega)
    # piston leakage, laminar gap flow
    mleak = np.zeros_like(p)
    if inp.piston_gap_m > 0:
        cond = math.pi * kin.bore_m * inp.piston_gap_m**3 / (12 * mu * inp.piston_length_m)
        mleak = np.where(p > ps, rho, rho_in) * cond * (p - ps)
    hleak = np.where(p > ps, h, h_in) * factors["leak"]
    ms, md = result.suction_mass_flow_kg_s, result.discharge_mass_flow_kg_s
    md_fwd = _integral(th, np.maximum(md, 0), omega)
    h_back = _integral(th, np.maximum(md, 0) * h, omega) / md_fwd
    terms = {
        "suction_in": _integral(th, np.maximum(ms, 0) * h_in * factors["suction_in"], omega),
        "suction_back": -_integral(th, np.maximum(-ms, 0) * h * factors["suction_back"], omega),
        "discharge_out": -_integral(th, np.maximum(md, 0) * h * factors["discharge_out"],
                                    omega),
        "discharge_back": _integral(th, np.maximum(-md, 0), omega) * h_back
        * factors["discharge_back"],
        "leak": -_integral(th, mleak * hleak, omega),
    }
    # end states: CoolProp at the first sample; the kernel's final state
    m0 = rho[0] * vol[0]
    u0 = h[0] - p[0] / rho[0]
    m1, big_u1 = float(result.final_state[0]), float(result.final_state[1])
    d_u = big_u1 - m0 * u0
    d_m = m1 - m0
    energy_res = work + heat + sum(terms.values()) - d_u
    m_in = _integral(th, np.maximum(ms, 0), omega)
    m_through = (mf["suction_in"] * m_in
                 - mf["suction_back"] * _integral(th, np.maximum(-ms, 0), omega)
                 - mf["discharge_out"] * md_fwd
                 + mf["discharge_back"] * _integral(th, np.maximum(-md, 0), omega)
                 - mf["leak"] * _integral(th, mleak, omega))
    return {"energy_residual": energy_res / work, "mass_residual": (m_through - d_m) / m_in,
            "work_j": work, "heat_j": heat, "delta_u_j": d_u, "delta_m_kg": d_m, **terms,
            "leak_kg": _integral(th, mleak, omega)}


RIG_STREAMS = ("disc_in", "disc_back", "valve_out", "valve_back")


def rig_balance(result, *, factors=None, mass_factors=None):
    """Mass and energy residuals of the rig manifold over a run, from its samples.

    The rig gas is the documented ideal gas (docs/rig.md: R, kappa of the gas table, so
    ``h = cp T``, ``U = p V / (kappa - 1)``, ``m = p V / (R T)``); the manifold is adiabatic.
    Streams: supply gas ``cp T_supply`` into the manifold through the disc, manifold gas
    back through it, manifold gas out through the valve, room gas ``cp T_room`` back
    through it. Residuals relative to the mass and energy brought in through the disc."""
    from rom.rig import GASES

    factors = {**{s: 1.0 for s in RIG_STREAMS}, **(factors or {})}
    mass_factors = {**{s: 1.0 for s in RIG_STREAMS}, **(mass_factors or {})}
    inp = result.inputs
    r, kappa = GASES[inp.gas]
    cp = kappa * r / (kappa - 1)
    v = inp.manifold_volume_m3
    t = result.time_s
    p = result.differential_pressure_pa + inp.atmospheric_pressure_pa
    temp = result.manifold_temperature_k
    md, mv = result.disc_mass_flow_kg_s, result.valve_mass_flow_kg_s
    t_sup = t_room = inp.temperature_k

    def integral(values):
        # cubic spline through the samples onto a grid shifted by half a sample, Simpson
        spline = CubicSpline(t, values)
        n = 2 * (t.size - 1)
        grid = np.concatenate([[t[0]], t[0] + (np.arange(n) + 0.5) * (t[-1] - t[0]) / n,
                               [t[-1]]])
        return float(simpson(spline(grid), x=grid))

    mass = {"disc_in": integral(np.maximum(md, 0)), "disc_back": -integral(np.maximum(-md, 0)),
            "valve_out": -integral(np.maximum(mv, 0)),
            "valve_back": integral(np.maximum(-mv, 0))}
    energy = {
        "disc_in": integral(np.maximum(md, 0) * cp * t_sup * factors["disc_in"]),
        "disc_back": -integral(np.maximum(-md, 0) * cp * temp * factors["disc_back"]),
        "valve_out": -integral(np.maximum(mv, 0) * cp * temp * factors["valve_out"]),
        "valve_back": integral(np.maximum(-mv, 0) * cp * t_room * factors["valve_back"]),
    }
    m = p * v / (r * temp)
    big_u = p * v / (kappa - 1)
    d_m, d_u = m[-1] - m[0], big_u[-1] - big_u[0]
    mass_res = sum(mass[s] * mass_factors[s] for s in RIG_STREAMS) - d_m
    energy_res = sum(energy.values()) - d_u
    return {"mass_residual": mass_res / mass["disc_in"],
            "energy_residual": energy_res / energy["disc_in"], "mass": mass, "energy": energy,
            "delta_m_kg": d_m, "delta_u_j": d_u}
