"""Measured data files (CSV with the unit in each column name) and model-measurement metrics.

A file is a CSV with one header row; lines starting with ``#`` before it carry metadata as
``# key = value`` (numbers, ``[x, y]`` arrays or strings), e.g. ``# valve = suction``,
``# gauge_position_m = [0.004, 0.0]`` or a case key such as
``# operating_point.condensing_temperature_k = 318.15`` (the operating point of that file).
Every column named ``<quantity>_<unit>`` is converted to SI on reading; a known quantity
without a unit is an error (never a guess). Known quantities and units:

| quantity | units (SI first) |
|---|---|
| ``time`` | ``s``, ``ms``, ``us`` |
| ``lift``, ``suction_lift``, ``discharge_lift`` | ``m``, ``mm``, ``um`` |
| ``dp``, ``pressure`` | ``pa``, ``kpa``, ``mbar``, ``bar``, ``psi`` |
| ``crank_angle`` | ``deg``, ``rad`` |
| ``strain``, ``suction_strain``, ``discharge_strain`` | ``1`` (strain), ``ue`` (microstrain) |
"""

from __future__ import annotations

import csv
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from reedcore.errors import ReedsimError

logger = logging.getLogger(__name__)


class DataFileError(ReedsimError, ValueError):
    """A measured-data file that cannot be used; names the file, row or column."""


_LENGTH = {"m": 1.0, "mm": 1e-3, "um": 1e-6}
_UNITS = {
    "time": ({"s": 1.0, "ms": 1e-3, "us": 1e-6}, "s"),
    "lift": (_LENGTH, "m"),
    "suction_lift": (_LENGTH, "m"),
    "discharge_lift": (_LENGTH, "m"),
    "dp": ({"pa": 1.0, "kpa": 1e3, "mbar": 100.0, "bar": 1e5, "psi": 6894.757293168}, "pa"),
    "pressure": ({"pa": 1.0, "kpa": 1e3, "mbar": 100.0, "bar": 1e5, "psi": 6894.757293168},
                 "pa"),
    "crank_angle": ({"deg": 1.0, "rad": 180.0 / math.pi}, "deg"),
    "strain": ({"1": 1.0, "ue": 1e-6}, "1"),
    "suction_strain": ({"1": 1.0, "ue": 1e-6}, "1"),
    "discharge_strain": ({"1": 1.0, "ue": 1e-6}, "1"),
}


@dataclass(frozen=True)
class MeasuredData:
    """Columns in SI (named ``<quantity>_<SI unit>``), metadata and the source units."""

    path: str
    columns: dict = field(repr=False)
    metadata: dict
    source_units: dict
    first_data_line: int = 2

    def has(self, name: str) -> bool:
        return name in self.columns

    def require(self, *names: str) -> None:
        missing = [n for n in names if n not in self.columns]
        if missing:
            have = ", ".join(sorted(self.source_units.values())) or "none"
            raise DataFileError(f"{self.path}: missing column(s) {', '.join(missing)} (any "
                                f"unit, e.g. {missing[0].rsplit('_', 1)[0]}_mm); found: {have}")

    def __getitem__(self, name: str) -> np.ndarray:
        self.require(name)
        return self.columns[name]

    def check_increasing(self, name: str) -> None:
        x = self[name]
        bad = np.flatnonzero(np.diff(x) <= 0)
        if bad.size:
            raise DataFileError(f"{self.path}: row {self.first_data_line + bad[0] + 1}: column "
                                f"{self.source_units[name]} not increasing "
                                f"({x[bad[0]]:g} then {x[bad[0] + 1]:g} in SI)")


def _parse_value(text: str):
    text = text.strip()
    if text.startswith("[") and text.endswith("]"):
        return [_parse_value(p) for p in text[1:-1].split(",") if p.strip()]
    try:
        return float(text)
    except ValueError:
        return text.strip("\"'")


def _column_name(raw: str, path: str):
    """(SI name, factor) of a column; None for an unknown column; error for a missing unit."""
    name = raw.strip().lower()
    if name in _UNITS:
        units = ", ".join(f"{name}_{u}" for u in _UNITS[name][0])
        raise DataFileError(f"{path}: column {raw.strip()!r}: no unit in the name (expected "
                            f"one of {units})")
    if name.endswith("_microstrain"):
        name = name[: -len("_microstrain")] + "_ue"
    if name == "microstrain":
        name = "strain_ue"
    base, _, unit = name.rpartition("_")
    if base in _UNITS:
        table, si = _UNITS[base]
        if unit not in table:
            raise DataFileError(f"{path}: column {raw.strip()!r}: unknown unit {unit!r} (expected "
                                f"one of {', '.join(table)})")
        return f"{base}_{si}", table[unit]
    if name in ("strain_1",):
        return "strain_1", 1.0
    return None


def read_measured(path) -> MeasuredData:
    """Read a measured-data CSV (module docstring); all checks name the row or column."""
    p = Path(path)
    try:
        lines = p.read_text("utf-8").splitlines()
    except FileNotFoundError:
        raise DataFileError(f"{p}: file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DataFileError(f"{p}: cannot read ({exc})") from None
    meta, i = {}, 0
    while i < len(lines) and (lines[i].startswith("#") or not lines[i].strip()):
        body = lines[i].lstrip("#").strip()
        for sep in ("=", ":"):
            if sep in body:
                key, value = body.split(sep, 1)
                meta[key.strip()] = _parse_value(value)
                break
        i += 1
    if i >= len(lines):
        raise DataFileError(f"{p}: no header row")
    rows = list(csv.reader(lines[i:]))
    header, body = rows[0], [r for r in rows[1:] if r and any(c.strip() for c in r)]
    cols, units, idx = {}, {}, {}
    for j, raw in enumerate(header):
        parsed = _column_name(raw, str(p))
        if parsed is None:
            logger.debug("%s: ignoring column %r", p, raw)
            continue
        si, factor = parsed
        if si in idx:
            raise DataFileError(f"{p}: columns {units[si]!r} and {raw.strip()!r} are the same "
                                "quantity")
        idx[si], units[si] = (j, factor), raw.strip()
    if not idx:
        raise DataFileError(f"{p}: no known column (e.g. time_s, lift_mm, dp_kpa, "
                            "crank_angle_deg)")
    first = i + 2
    for si, (j, factor) in idx.items():
        vals = np.empty(len(body))
        for k, r in enumerate(body):
            try:
                vals[k] = float(r[j]) * factor
            except (IndexError, ValueError):
                cell = r[j] if j < len(r) else "<missing>"
                raise DataFileError(f"{p}: row {first + k}: column {units[si]!r}: "
                                    f"not a number ({cell!r})") from None
            if not math.isfinite(vals[k]):
                raise DataFileError(f"{p}: row {first + k}: column {units[si]!r}: "
                                    f"{r[j].strip()} (expected a finite number)")
        cols[si] = vals
    return MeasuredData(str(p), cols, meta, units, first)


# ---------------------------------------------------------------------------------------
# model against measurement over one revolution

#: lifts below this fraction of a trace's peak count as closed when finding events in both
#: the measured and the model trace (a probe's noise floor; the same rule for both)
CLOSED_THRESHOLD_FRACTION = 0.02


def wrap_deg(angle: float) -> float:
    """An angle difference in (-180, 180]."""
    a = (angle + 180.0) % 360.0 - 180.0
    return 180.0 if a == -180.0 else a


def _uniform_revolution(theta_deg, lift_m, n):
    th = np.mod(np.asarray(theta_deg, float), 360.0)
    order = np.argsort(th, kind="stable")
    grid = np.arange(n) * 360.0 / n
    return np.interp(grid, th[order], np.asarray(lift_m, float)[order], period=360.0)


def _events(x):
    from rom.events import valve_events

    x = np.asarray(x, float)
    peak = x.max()
    clean = np.where(x <= CLOSED_THRESHOLD_FRACTION * peak, 0.0, x)
    return valve_events(clean)


def compare_lift(model_theta_deg, model_lift_m, measured_theta_deg, measured_lift_m, *,
                 grid_points: int = 1440) -> dict:
    """RMS lift error relative to the measured peak, event-angle and flutter differences.

    The model trace is interpolated (periodic in crank angle) at the measured angles for the
    RMS error; both traces are resampled on one uniform grid of ``grid_points`` per
    revolution for the events (docs/interfaces.md "Events", with the closed threshold above).
    Differences are measured minus model; angles in (-180, 180].
    """
    tm, xm = np.asarray(model_theta_deg, float), np.asarray(model_lift_m, float)
    te, xe = np.asarray(measured_theta_deg, float), np.asarray(measured_lift_m, float)
    order = np.argsort(np.mod(tm, 360.0), kind="stable")
    model_at = np.interp(np.mod(te, 360.0), np.mod(tm, 360.0)[order], xm[order], period=360.0)
    peak_meas = float(xe.max())
    rms = float(np.sqrt(np.mean((xe - model_at) ** 2)))
    ev_m = _events(_uniform_revolution(tm, xm, grid_points))
    ev_e = _events(_uniform_revolution(te, xe, grid_points))

    def diff(a, b):
        return None if a is None or b is None else wrap_deg(a - b)

    return {
        "rms_lift_error_m": rms,
        "rms_lift_error_fraction": rms / peak_meas if peak_meas > 0 else None,
        "measured_peak_lift_m": peak_meas, "model_peak_lift_m": float(xm.max()),
        "measured_open_angle_deg": ev_e.open_angle_deg, "model_open_angle_deg": ev_m.open_angle_deg,
        "open_angle_difference_deg": diff(ev_e.open_angle_deg, ev_m.open_angle_deg),
        "measured_close_angle_deg": ev_e.close_angle_deg,
        "model_close_angle_deg": ev_m.close_angle_deg,
        "close_angle_difference_deg": diff(ev_e.close_angle_deg, ev_m.close_angle_deg),
        "measured_flutter_oscillations": ev_e.flutter_oscillations,
        "model_flutter_oscillations": ev_m.flutter_oscillations,
        "flutter_difference": ev_e.flutter_oscillations - ev_m.flutter_oscillations,
    }


def beam_strain_per_lift(*, gauge_from_clamp_m: float, port_center_m: float,
                         thickness_m: float) -> float:
    """Surface strain per metre of port lift of a cantilever loaded by a point force at the port.

    ``M(s) = F (a - s)``, ``x(a) = F a^3 / (3 E I)``, ``eps = (h / 2) M / (E I)``, so
    ``eps / x = 3 h (a - s) / (2 a^3)`` for ``s < a`` (Euler-Bernoulli; independent of E
    and width). Positive: tension on the seat face for a lift away from the seat.
    """
    a, s = port_center_m, gauge_from_clamp_m
    if not 0 <= s < a:
        raise DataFileError(f"gauge position {s:g} m from the clamp: expected a gauge between "
                            f"the clamp and the port centre ({a:g} m) for the beam conversion")
    return 1.5 * thickness_m * (a - s) / a**3
