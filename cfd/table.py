"""The flow table (cfd -> rom): effective flow and force areas against lift, in 3D units.

One table per (valve, backend, section), as defined in ``docs/interfaces.md`` ("Flow table"):
``lift_m`` from 0 to the top of the range, ``effective_flow_area_m2`` (``A_ef``),
``effective_force_area_m2`` (``A_fe``), with ``A_ef(0) = 0`` and ``A_fe(0)`` the backend's
limit. Planar sections are turned into 3D areas with the 2D -> 3D rule: per-unit-depth values
times half the port perimeter, ``pi d / 2``.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cfd.errors import FlowError
from cfd.registry import SectionFlow, get_backend, port_area_3d
from geometry.errors import GeometryError
from geometry.sections import KINDS, flow_section

logger = logging.getLogger(__name__)

#: top of the lift range without a stop, as a fraction of the port diameter
LIFT_RANGE_WITHOUT_STOP = 0.4


@dataclass(frozen=True, eq=False)
class FlowTable:
    """Effective flow and force areas against lift (3D units, ``docs/interfaces.md``).

    Attributes:
        lift_m: increasing lifts, the first is 0.
        effective_flow_area_m2: ``A_ef = mdot / sqrt(2 rho0 dp0)``; 0 at lift 0.
        effective_force_area_m2: ``A_fe = F / dp0``; the backend's limit at lift 0.
        backend: backend name (``"potential"``, ``"navier_stokes"``).
        section: ``"planar"`` or ``"axisymmetric"`` (what was actually solved).
        reynolds_number: ``U_port d / nu`` of a viscous solve, ``None`` for potential flow.
        geometry_hash: hash of the geometry and solver options behind the table.
        port_area_m2: ``pi d^2 / 4``.
        port_diameter_m: ``d``.
        notes: statements about the table (e.g. a section fallback), for reports.
        info: per-lift diagnostics from the backend (JSON-serialisable).
    """

    lift_m: np.ndarray
    effective_flow_area_m2: np.ndarray
    effective_force_area_m2: np.ndarray
    backend: str
    section: str
    reynolds_number: float | None
    geometry_hash: str
    port_area_m2: float
    port_diameter_m: float
    notes: tuple[str, ...] = ()
    info: tuple[dict, ...] = field(default=(), repr=False)

    def __post_init__(self):
        for name in ("lift_m", "effective_flow_area_m2", "effective_force_area_m2"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        n = len(self.lift_m)
        if self.effective_flow_area_m2.shape != (n,) or self.effective_force_area_m2.shape != (n,):
            raise FlowError("flow table: lift and area columns differ in length")
        if n < 2 or self.lift_m[0] != 0.0 or np.any(np.diff(self.lift_m) <= 0.0):
            raise FlowError("flow table: lift_m must start at 0 and increase")
        if self.section not in KINDS:
            raise FlowError(f"flow table: section {self.section!r}: expected one of {KINDS}")

    @property
    def cd(self) -> np.ndarray:
        """Port discharge coefficient ``A_ef / A_port``."""
        return self.effective_flow_area_m2 / self.port_area_m2

    @property
    def cf(self) -> np.ndarray:
        """Force coefficient ``A_fe / A_port``."""
        return self.effective_force_area_m2 / self.port_area_m2

    @property
    def cd_curtain(self) -> np.ndarray:
        """Curtain coefficient ``A_ef / (pi d h)`` (``nan`` at lift 0)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            out = self.effective_flow_area_m2 / (math.pi * self.port_diameter_m * self.lift_m)
        out[0] = np.nan
        return out

    @property
    def gap_mach_number(self) -> np.ndarray:
        """Gap Mach number per row at the operating point (:mod:`cfd.compressible`, stored in
        ``info`` by :func:`cfd.compressible.with_gap_mach`); ``nan`` at lift 0 and where the
        table carries none."""
        out = np.full(len(self.lift_m), np.nan)
        if len(self.info) == len(self.lift_m) - 1:
            for i, row in enumerate(self.info, start=1):
                value = row.get("gap_mach_number")
                if value is not None:
                    out[i] = float(value)
        return out

    @property
    def choked(self) -> np.ndarray:
        """Rows whose operating mass flow would choke (:mod:`cfd.compressible`)."""
        out = np.zeros(len(self.lift_m), dtype=bool)
        if len(self.info) == len(self.lift_m) - 1:
            out[1:] = [bool(row.get("choked", False)) for row in self.info]
        return out

    def to_dict(self) -> dict:
        """Plain JSON types (NaN becomes ``None``)."""
        def clean(a):
            return [None if not math.isfinite(x) else float(x) for x in np.asarray(a)]

        return {
            "backend": self.backend,
            "section": self.section,
            "reynolds_number": self.reynolds_number,
            "geometry_hash": self.geometry_hash,
            "port_diameter_m": self.port_diameter_m,
            "port_area_m2": self.port_area_m2,
            "lifts_m": clean(self.lift_m),
            "effective_flow_area_m2": clean(self.effective_flow_area_m2),
            "effective_force_area_m2": clean(self.effective_force_area_m2),
            "cd": clean(self.cd),
            "cf": clean(self.cf),
            "cd_curtain": clean(self.cd_curtain),
            "gap_mach_number": clean(self.gap_mach_number),
            "choked": [bool(x) for x in self.choked],
            "notes": list(self.notes),
        }

    def to_json(self, path: str | Path) -> Path:
        """Write the table as JSON (atomically); returns the path."""
        data = self.to_dict()
        data["info"] = list(self.info)
        return _write_atomic(Path(path), json.dumps(data, indent=2, default=_json_default) + "\n")

    def to_csv(self, path: str | Path) -> Path:
        """Write the table as CSV with a commented metadata header (atomically)."""
        lines = [f"# backend = {self.backend}", f"# section = {self.section}",
                 f"# reynolds_number = {self.reynolds_number}",
                 f"# geometry_hash = {self.geometry_hash}",
                 f"# port_diameter_m = {self.port_diameter_m!r}",
                 f"# port_area_m2 = {self.port_area_m2!r}"]
        lines += [f"# note: {n}" for n in self.notes]
        lines.append("lift_m,effective_flow_area_m2,effective_force_area_m2,cd,cf,"
                     "gap_mach_number")
        for row in zip(self.lift_m, self.effective_flow_area_m2, self.effective_force_area_m2,
                       self.cd, self.cf, self.gap_mach_number, strict=True):
            lines.append(",".join(f"{x:.10g}" for x in row))
        return _write_atomic(Path(path), "\n".join(lines) + "\n")

    @classmethod
    def from_json(cls, path: str | Path) -> FlowTable:
        """Read a table written by :meth:`to_json`."""
        try:
            data = json.loads(Path(path).read_text(encoding="utf-8"))
            return cls(lift_m=data["lifts_m"],
                       effective_flow_area_m2=data["effective_flow_area_m2"],
                       effective_force_area_m2=data["effective_force_area_m2"],
                       backend=data["backend"], section=data["section"],
                       reynolds_number=data["reynolds_number"],
                       geometry_hash=data["geometry_hash"], port_area_m2=data["port_area_m2"],
                       port_diameter_m=data["port_diameter_m"],
                       notes=tuple(data.get("notes", ())), info=tuple(data.get("info", ())))
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise FlowError(f"{path}: not a flow table JSON ({exc})") from None


def default_lifts(port_diameter_m: float, *, stop_lift_m: float | None = None,
                  count: int = 10, lift_max_m: float | None = None) -> np.ndarray:
    """``count`` lifts from 0 to the top of the range, evenly spaced.

    The top is ``lift_max_m`` when given (e.g. 1.2 x the largest lift of a probe cycle; it
    must not exceed the stop), otherwise the stop, otherwise ``0.4 d``.
    """
    if count < 2:
        raise FlowError(f"flow table: lifts = {count}: expected at least 2 (0 and the top)")
    if lift_max_m is not None:
        top = float(lift_max_m)
        if not (math.isfinite(top) and top > 0.0):
            raise FlowError(f"flow table: lift_max_m = {lift_max_m!r}: expected a lift > 0")
        if stop_lift_m is not None and top > stop_lift_m * (1.0 + 1e-12):
            raise FlowError(f"flow table: lift_max_m = {top:g} m is above the stop "
                            f"(stop_lift_m = {stop_lift_m:g} m): the reed cannot lift past it")
    else:
        top = LIFT_RANGE_WITHOUT_STOP * port_diameter_m if stop_lift_m is None else stop_lift_m
    if not top > 0.0:
        raise FlowError(f"flow table: top of the lift range {top!r} must be > 0")
    return np.linspace(0.0, top, count)


def flow_table(backend: str, *, port_diameter_m: float, reed_width_m: float,
               seat_land_width_m: float, lifts_m=None, section: str = "axisymmetric",
               reynolds_number: float | None = None, stop_lift_m: float | None = None,
               lift_count: int = 10, lift_max_m: float | None = None,
               section_options: dict | None = None, fields_callback=None,
               workers: int | None = None, opt_in_section: bool = False,
               **options) -> FlowTable:
    """Solve the flow section at each lift with ``backend`` and build the 3D table.

    Args:
        backend: registered backend name (``cfd.registry``).
        port_diameter_m, reed_width_m, seat_land_width_m: the 3D valve geometry.
        lifts_m: lifts to tabulate (0 is added if missing; 0 is the defined limit, never
            solved); default :func:`default_lifts` (``lift_count`` lifts up to
            ``lift_max_m``, or the stop, or ``0.4 d``).
        lift_max_m: top of the default lift range (issue 11 item 5: the stop, or 1.2 x the
            largest lift the cycle reaches); ``None`` keeps the stop / ``0.4 d`` default.
            Not allowed together with ``lifts_m``; above the stop is an error.
        section: ``"axisymmetric"`` or ``"planar"``. A backend that cannot solve the requested
            section falls back to ``"planar"`` with the 2D -> 3D rule; the table's ``section``
            and ``notes`` say so.
        reynolds_number: for viscous backends (required by them; ignored by inviscid ones).
        stop_lift_m: a lift above the stop is an error.
        section_options: extra keywords of :func:`geometry.sections.flow_section`.
        fields_callback: ``f(lift_m, SectionFlow)`` called after each solve (e.g. to write the
            field to disk); the table keeps no fields.
        workers: worker processes solving lifts in parallel (``concurrent.futures``, one lift
            per task); default: the number of CPUs for backends registered with
            ``parallel_lifts`` (``openfoam``), else 1 (in-process). Results do not depend on it.
        opt_in_section: solve ``section`` with a backend that supports it on request only
            (registry ``opt_in_sections``: ``potential`` on ``"axisymmetric"``, the
            axisymmetric free streamline); default ``False``: such a request falls back to
            the planar section like any unsupported one.
        **options: passed to the backend solve function.
    """
    record = get_backend(backend)
    if section not in KINDS:
        raise FlowError(f"flow table: section {section!r}: expected one of {KINDS}")
    notes = []
    solved = section
    if section not in record.sections and not (opt_in_section
                                               and section in record.opt_in_sections):
        solved = record.sections[0]
        notes.append(f"backend {backend!r} cannot solve the {section} section; the table uses "
                     f"the {solved} section and the 2D -> 3D rule")
        logger.info(notes[-1])
    if record.viscous:
        if reynolds_number is None:
            raise FlowError(f"flow backend {backend!r} needs a reynolds_number")
        options["reynolds_number"] = float(reynolds_number)
    else:
        reynolds_number = None
    if lifts_m is not None and lift_max_m is not None:
        raise FlowError("flow table: give either lifts_m or lift_max_m, not both")
    lifts = _check_lifts(port_diameter_m, stop_lift_m, lift_count, lifts_m, lift_max_m)
    section_options = dict(section_options or {})
    d = float(port_diameter_m)
    a_ef, a_fe, info = [0.0], [record.zero_lift_force_area(solved, d, seat_land_width_m)], []
    sections = []
    for lift in lifts[1:]:
        try:
            sections.append(flow_section(solved, lift_m=lift, port_diameter_m=d,
                                         reed_width_m=reed_width_m,
                                         seat_land_width_m=seat_land_width_m,
                                         **section_options))
        except GeometryError as exc:
            raise FlowError(f"flow table, lift {lift:.6g} m: {exc}") from None
    for lift, result in zip(lifts[1:], _solve_all(record, sections, options, workers),
                            strict=True):
        ef, fe = _to_3d(result, solved, d)
        a_ef.append(ef)
        a_fe.append(fe)
        info.append({"lift_m": float(lift), **result.info})
        note = result.info.get("table_note")
        if note and note not in notes:
            notes.append(note)
        if fields_callback is not None:
            fields_callback(float(lift), result)
    return FlowTable(lift_m=lifts, effective_flow_area_m2=a_ef, effective_force_area_m2=a_fe,
                     backend=backend, section=solved, reynolds_number=reynolds_number,
                     geometry_hash=geometry_hash(backend=backend, section=solved,
                                                 port_diameter_m=d, reed_width_m=reed_width_m,
                                                 seat_land_width_m=seat_land_width_m,
                                                 reynolds_number=reynolds_number,
                                                 section_options=section_options,
                                                 options=options),
                     port_area_m2=port_area_3d(d), port_diameter_m=d, notes=tuple(notes),
                     info=tuple(info))


def _solve_all(record, sections, options, workers):
    """Solve every section, in order; in worker processes when ``workers > 1``."""
    if workers is None:
        workers = (os.cpu_count() or 1) if record.parallel_lifts else 1
    if not (isinstance(workers, int) and workers >= 1):
        raise FlowError(f"flow table: workers = {workers!r}: expected an integer >= 1")
    workers = min(workers, len(sections))
    if record.solve_sequence is not None:
        yield from _solve_sequences(record, sections, options, workers)
        return
    if workers <= 1:
        for sec in sections:
            yield record.solve(sec, **options)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=workers,
                             mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [pool.submit(_solve_in_worker, record.name, sec, options) for sec in sections]
        try:
            for future in futures:
                yield future.result()
        finally:
            for future in futures:
                future.cancel()


def _solve_in_worker(backend: str, section, options: dict) -> SectionFlow:
    return get_backend(backend).solve(section, **options)


def _solve_sequences(record, sections, options, workers):
    """A backend that solves the lifts of a table together (``solve_sequence``): the lifts,
    sorted from the smallest, are cut into ``workers`` runs of neighbouring lifts, one
    sequence per worker (in-process for one). Results then depend on ``workers`` only
    through where a run starts (see the backend's ``solve_sequence``)."""
    order = sorted(range(len(sections)), key=lambda i: float(sections[i].lift_m))
    runs = [list(r) for r in np.array_split(np.array(order, dtype=int), max(workers, 1))
            if len(r)]
    out = [None] * len(sections)
    if len(runs) == 1:
        solved = [record.solve_sequence([sections[i] for i in runs[0]], **options)]
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=len(runs),
                                 mp_context=multiprocessing.get_context("spawn")) as pool:
            solved = list(pool.map(_solve_sequence_in_worker, [record.name] * len(runs),
                                   [[sections[i] for i in run] for run in runs],
                                   [options] * len(runs)))
    for run, results in zip(runs, solved, strict=True):
        for i, result in zip(run, results, strict=True):
            out[i] = result
    yield from out


def _solve_sequence_in_worker(backend: str, sections, options: dict):
    return get_backend(backend).solve_sequence(sections, **options)


def planar_to_3d(per_depth: float, port_diameter_m: float) -> float:
    """The 2D -> 3D rule: a per-unit-depth value of the full planar section times ``pi d / 2``."""
    return float(per_depth) * math.pi * port_diameter_m / 2.0


def _to_3d(result: SectionFlow, kind: str, d: float) -> tuple[float, float]:
    if kind == "planar":
        return (planar_to_3d(result.effective_flow_area, d),
                planar_to_3d(result.effective_force_area, d))
    return float(result.effective_flow_area), float(result.effective_force_area)


def _check_lifts(d, stop, count, lifts_m, lift_max_m=None) -> np.ndarray:
    if not (math.isfinite(d) and d > 0.0):
        raise FlowError(f"flow table: port_diameter_m = {d!r}: expected > 0")
    if stop is not None and not (math.isfinite(stop) and stop > 0.0):
        raise FlowError(f"flow table: stop_lift_m = {stop!r}: expected > 0 or absent")
    if lifts_m is None:
        return default_lifts(d, stop_lift_m=stop, count=count, lift_max_m=lift_max_m)
    lifts = np.atleast_1d(np.asarray(lifts_m, dtype=float))
    if lifts.size == 0 or not np.all(np.isfinite(lifts)):
        raise FlowError("flow table: lifts must be finite numbers")
    if np.any(lifts < 0.0):
        raise FlowError(f"flow table: lift {lifts.min():g} m < 0: lifts must be >= 0 "
                        "(0 is the table's defined limit)")
    if stop is not None and np.any(lifts > stop * (1.0 + 1e-12)):
        raise FlowError(f"flow table: lift {lifts.max():g} m is above the stop "
                        f"(stop_lift_m = {stop:g} m)")
    if np.any(np.diff(lifts) <= 0.0):
        raise FlowError("flow table: lifts must be strictly increasing")
    if lifts[0] > 0.0:
        lifts = np.concatenate([[0.0], lifts])
    return lifts


def geometry_hash(**parts) -> str:
    """SHA-256 of the geometry and options behind a table (stable JSON of ``parts``)."""
    text = json.dumps(parts, sort_keys=True, default=_json_default)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return repr(obj)


def _write_atomic(path: Path, text: str) -> Path:
    from reedcore.atomic import write_text

    return write_text(path, text)
