"""Design parameters of a study: case keys and derived valve ratios, parsed and applied.

A parameter is either a numeric case key (``suction_valve.reed.thickness_m``) or a derived
valve ratio to the baseline (``suction_valve.stiffness_ratio``, ``suction_valve.mass_ratio``,
as in the reference method's study of performance against k/k0). Case keys change the case
(and so rebuild structure and flow); ratios change only the cycle's valve model.

Ratios act on every mode of the valve's mode table (docs/interfaces.md "Mode table"): with the
port-referred mass ``m = 1 / phi_port^2`` scaled by ``mass_ratio`` and the stiffness
``k = omega^2 m`` by ``stiffness_ratio``,

    phi_port' = phi_port / sqrt(mass_ratio),  gamma_port' = gamma_port / sqrt(mass_ratio)
    omega'    = omega * sqrt(stiffness_ratio / mass_ratio)

so ``eta = gamma / (A_port phi)`` (the mode shape) is kept: an ideal tuning mass and spring.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace

import numpy as np

from reedsim.case import Case, CaseError
from reedsim.case.schema import SECTIONS, VALVES
from rom.valve import ValveModel

RATIO_NAMES = ("stiffness_ratio", "mass_ratio")
RATIO_KEYS = tuple(f"{v}.{r}" for v in VALVES for r in RATIO_NAMES)

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


class StudyError(CaseError):
    """A study that cannot run as asked (bad key, range, objective or constraint)."""


@dataclass(frozen=True)
class Parameter:
    """One design variable: its key and either grid values (sweep) or bounds (optimise)."""

    key: str
    values: tuple[float, ...] = ()
    lower: float | None = None
    upper: float | None = None

    @property
    def is_ratio(self) -> bool:
        return self.key in RATIO_KEYS

    @property
    def is_integer(self) -> bool:
        return _case_key(self.key).kind is int if not self.is_ratio else False

    def coerce(self, value: float):
        """The value as the case stores it (an int key gets an int)."""
        return int(round(value)) if self.is_integer else float(value)


def _case_key(key: str):
    section, _, name = key.rpartition(".")
    for k in SECTIONS.get(section, ()):
        if k.name == name:
            return k
    return None


def check_key(key: str) -> None:
    """Raise a :class:`StudyError` naming ``key`` unless it can be varied."""
    if key in RATIO_KEYS:
        return
    spec = _case_key(key)
    if spec is None:
        ratios = ", ".join(RATIO_KEYS)
        raise StudyError(f"--vary {key}: unknown key (expected a case key such as "
                         f"suction_valve.reed.thickness_m, see docs/case.md, or a ratio: "
                         f"{ratios})")
    if spec.kind not in (float, int):
        raise StudyError(f"--vary {key}: not a numeric key (it is {spec.kind.__name__})")


def _numbers(rng: str, sep: str, what: str) -> list[str]:
    """``rng`` cut at ``sep``, each piece checked to be a number (an error names ``what``)."""
    parts = [p.strip() for p in rng.split(sep)]
    for p in parts:
        if not re.fullmatch(_NUMBER, p):
            raise StudyError(f"{what}: {p!r} is not a number")
    return parts


def _split(text: str, flag: str) -> tuple[str, list[str]]:
    key, sep, rng = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise StudyError(f"{flag} {text!r}: expected KEY=RANGE")
    return key, _numbers(rng, ":", f"{flag} {text!r}")


def parse_values(rng: str, what: str) -> tuple[float, ...]:
    """``START:STOP:N`` (N >= 1 evenly spaced values), ``V1,V2,...`` or one value ``V`` ->
    the values; an error names ``what`` (the flag and the text the user gave)."""
    rng = rng.strip()
    if "," in rng or ":" not in rng:   # listed values, or one value
        return tuple(float(p) for p in _numbers(rng, ",", what))
    parts = _numbers(rng, ":", what)
    if len(parts) != 3:
        raise StudyError(f"{what}: expected START:STOP:N, V1,V2,... or one value")
    start, stop, n = float(parts[0]), float(parts[1]), float(parts[2])
    if n != int(n) or n < 1:
        raise StudyError(f"{what}: empty range (N = {parts[2]}, expected an integer >= 1)")
    if int(n) > 1 and start == stop:
        raise StudyError(f"{what}: empty range (START = STOP with N > 1)")
    return tuple(float(f"{v:.12g}") for v in np.linspace(start, stop, int(n)))


def parse_sweep(text: str) -> Parameter:
    """``KEY=START:STOP:N`` (N >= 1 points, evenly spaced), ``KEY=V1,V2,...`` (listed) or
    ``KEY=V`` (one value)."""
    key, sep, rng = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise StudyError(f"--vary {text!r}: expected KEY=START:STOP:N or KEY=V1,V2,...")
    check_key(key)
    return _finish(Parameter(key, parse_values(rng, f"--vary {text!r}")), text)


def _finish(p: Parameter, text: str) -> Parameter:
    if not p.values:
        raise StudyError(f"--vary {text!r}: empty range")
    if p.is_integer:
        vals = tuple(dict.fromkeys(p.coerce(v) for v in p.values))
        p = replace(p, values=vals)
    if p.is_ratio and min(p.values) <= 0:
        raise StudyError(f"--vary {text!r}: a ratio must be > 0")
    return p


def parse_bounds(text: str) -> Parameter:
    """``KEY=LOW:HIGH`` with LOW < HIGH."""
    key, parts = _split(text, "--vary")
    check_key(key)
    if len(parts) != 2:
        raise StudyError(f"--vary {text!r}: expected KEY=LOW:HIGH")
    low, high = float(parts[0]), float(parts[1])
    if not low < high:
        raise StudyError(f"--vary {text!r}: empty range (expected LOW < HIGH)")
    p = Parameter(key, lower=low, upper=high)
    if p.is_ratio and low <= 0:
        raise StudyError(f"--vary {text!r}: a ratio must be > 0")
    return p


def check_against_case(case: Case, params: list[Parameter]) -> None:
    """Validate every end of every range against the case (so a bad value fails at once)."""
    keys = [p.key for p in params]
    dup = {k for k in keys if keys.count(k) > 1}
    if dup:
        raise StudyError(f"--vary: key given more than once: {', '.join(sorted(dup))}")
    for p in params:
        if p.is_ratio:
            continue
        ends = (p.values[0], p.values[-1]) if p.values else (p.lower, p.upper)
        for v in ends:
            try:
                case.replace({p.key: p.coerce(v)})
            except CaseError as exc:
                raise StudyError(f"--vary {p.key}: value {v:g} is not valid for the case "
                                 f"({exc})") from None


def split_point(point: dict[str, float]) -> tuple[dict, dict[str, dict[str, float]]]:
    """``(case_changes, ratios)`` with ``ratios = {"suction": {"mass_ratio": 2.0}, ...}``."""
    changes, ratios = {}, {}
    for key, value in point.items():
        if key in RATIO_KEYS:
            valve, name = key.split(".")
            ratios.setdefault(valve.removesuffix("_valve"), {})[name] = float(value)
        else:
            changes[key] = value
    return changes, ratios


def scale_valve(valve: ValveModel, *, stiffness_ratio: float = 1.0,
                mass_ratio: float = 1.0) -> ValveModel:
    """The valve with its port-referred stiffness and mass scaled (module docstring)."""
    if not (stiffness_ratio > 0 and mass_ratio > 0):
        raise StudyError(f"{valve.name}_valve ratios: expected stiffness_ratio > 0 and "
                         f"mass_ratio > 0, got {stiffness_ratio}, {mass_ratio}")
    if stiffness_ratio == 1.0 and mass_ratio == 1.0:
        return valve
    root_m = math.sqrt(mass_ratio)
    freq = math.sqrt(stiffness_ratio / mass_ratio)
    modes = tuple(replace(m, phi_port=m.phi_port / root_m, gamma_port=m.gamma_port / root_m,
                          frequency_hz=m.frequency_hz * freq) for m in valve.modes)
    static = valve.static_stiffness_n_per_m
    changes = {"static_stiffness_n_per_m": None if static is None else static * stiffness_ratio}
    stress = getattr(valve, "stress_per_modal_coordinate_pa", None)
    if stress is not None:  # the same stress per unit lift: x = phi q, phi' = phi / sqrt(m)
        changes["stress_per_modal_coordinate_pa"] = tuple(v / root_m for v in stress)
    return replace(valve, modes=modes, **changes)
