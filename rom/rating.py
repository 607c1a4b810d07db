"""Rating conventions, the loss model of the electrical power, and the shell heat balance.

A compressor's cooling capacity is a *rated* quantity: the mass flow the cylinder delivers
times the enthalpy rise ``h_suction - h_liquid`` a refrigeration circuit would give it, with
the suction-gas and liquid states fixed by a convention (EN 12900, Table 1 lists both):

=================  =============================  =====================================
convention         suction gas at the inlet       liquid at the expansion device
=================  =============================  =====================================
``ashrae_lbp``     32.2 C (90 F)                  32.2 C (90 F), subcooled
``cecomaf``        32 C                           saturated at the condensing temperature
                                                  (no subcooling)
``custom``         the case's temperature         the case's temperature (absent or equal to
                                                  the condensing temperature: saturated)
=================  =============================  =====================================

Both conventions rate the *same* compressor state at the same suction gas: the mass flow
and the power do not change, the capacity changes by the ratio of the enthalpy rises.

Electrical power (``electrical_power_w``) from the indicated power ``P_ind``:

    P_shaft = P_ind / eta_mech + (T_c + c_v omega) omega
    P_el    = P_shaft / eta_motor + P_0

``eta_mech`` (friction proportional to the gas load: piston side force, crank bearings),
``T_c`` a constant friction torque (seals, bearing preload), ``c_v`` a viscous friction
torque per unit shaft speed (oil shear in the journal bearings and the piston gap),
``eta_motor`` the motor's marginal efficiency (copper and load-proportional losses) and
``P_0`` its load-independent loss (iron losses, electronics). The motor efficiency against
load ``P_shaft / P_el`` therefore rises with load towards ``eta_motor``. With the defaults
(``T_c = c_v = P_0 = 0``) the model is the two fixed efficiencies of before.

Shell heat balance (:class:`ShellBalance`, ``[suction_heating] model = "shell_balance"``):
the suction gas takes up a fraction ``loss_fraction`` of the motor and friction losses and
a conductance ``UA`` times ``T_shell - T_suction`` on its way from the inlet to the suction
valve:

    mdot cp (T_in - T_suction) = f_loss (P_el - P_ind) + UA (T_shell - T_suction)

solved for the cylinder-inlet temperature ``T_in`` inside the cycle's periodic iteration
(:func:`rom.cycle.simulate`): after every revolution ``T_in`` moves to the balance's value
for that revolution, and the cycle is converged when it is periodic and ``T_in`` is within
``tolerance_k`` of its balance value. Lower speed (less mass flow, losses not falling as
fast) heats the gas more: the balance, not a fitted speed term, gives the speed trend of
suction heating.
"""

from __future__ import annotations

from dataclasses import dataclass

from rom.errors import ModelError

#: conventions by name: (suction gas temperature [K], liquid temperature [K] or None for
#: saturated liquid at the condensing temperature)
CONVENTIONS: dict[str, tuple[float | None, float | None]] = {
    "ashrae_lbp": (305.35, 305.35),
    "cecomaf": (305.15, None),
    "custom": (None, None),
}


@dataclass(frozen=True)
class RatingConvention:
    """The suction-gas and liquid states a capacity is rated at."""

    name: str
    suction_temperature_k: float
    liquid_temperature_k: float | None   # None: saturated liquid at the condensing pressure

    @property
    def liquid_saturated(self) -> bool:
        return self.liquid_temperature_k is None

    def describe(self) -> dict:
        return {"convention": self.name, "suction_temperature_k": self.suction_temperature_k,
                "liquid_temperature_k": self.liquid_temperature_k,
                "liquid_saturated": self.liquid_saturated}


def rating_convention(name: str, *, suction_temperature_k: float | None = None,
                      liquid_temperature_k: float | None = None) -> RatingConvention:
    """The convention ``name``; ``custom`` takes its temperatures from the arguments
    (``liquid_temperature_k`` None: saturated liquid)."""
    if name not in CONVENTIONS:
        raise ModelError(f"rating convention {name!r}: expected one of "
                         f"{', '.join(CONVENTIONS)}")
    ts, tl = CONVENTIONS[name]
    if name == "custom":
        if suction_temperature_k is None:
            raise ModelError("rating convention 'custom' needs a suction gas temperature")
        ts, tl = suction_temperature_k, liquid_temperature_k
    return RatingConvention(name, float(ts), None if tl is None else float(tl))


#: a revolution that delivers less than this share of its swept volume (at the suction
#: density: its volumetric efficiency) does not pump. The shell balance has no solution there
#: (the heat would go into no gas) and holds the inlet (rom.cycle); reedsim.pipeline.status
#: calls such a cycle "not pumping" by the same share.
NO_FLOW_SHARE = 1e-3


@dataclass(frozen=True)
class ShellBalance:
    """Suction-gas heating from a shell heat balance (module docstring)."""

    loss_fraction: float          # of the motor and friction losses, into the suction gas
    conductance_w_k: float        # shell to suction gas
    shell_temperature_k: float
    tolerance_k: float = 0.005    # tolerance on the cylinder-inlet temperature

    def __post_init__(self):
        if not 0 <= self.loss_fraction <= 1:
            raise ModelError("suction heating loss_fraction: expected a value in [0, 1]")
        if self.conductance_w_k < 0:
            raise ModelError("suction heating conductance_w_k: expected a value >= 0")

    def heat_w(self, *, electrical_power_w: float, indicated_power_w: float,
               suction_temperature_k: float) -> float:
        """Heat taken up by the suction gas [W]."""
        losses = max(electrical_power_w - indicated_power_w, 0.0)
        return (self.loss_fraction * losses
                + self.conductance_w_k * (self.shell_temperature_k - suction_temperature_k))


def shaft_power_w(indicated_power_w: float, speed_hz: float, *, mechanical_efficiency: float,
                  friction_torque_n_m: float = 0.0,
                  viscous_friction_n_m_s: float = 0.0) -> float:
    """``P_ind / eta_mech + (T_c + c_v omega) omega`` (module docstring)."""
    omega = 2.0 * 3.141592653589793 * speed_hz
    return (indicated_power_w / mechanical_efficiency
            + (friction_torque_n_m + viscous_friction_n_m_s * omega) * omega)


def electrical_power_w(shaft_power: float, *, motor_efficiency: float,
                       motor_constant_loss_w: float = 0.0) -> float:
    """``P_shaft / eta_motor + P_0`` (module docstring)."""
    return shaft_power / motor_efficiency + motor_constant_loss_w
