"""Named-design comparisons from a study file (``reedsim sweep --study FILE``).

A study file (TOML) names a base case and a list of designs, each a set of changes (case
keys or valve ratios) to the base; the first design is the baseline::

    [study]
    title = "..."
    case = "baseline.toml"          # relative to the study file; absent: the default case

    [designs.baseline]              # no changes

    [designs.modified]
    "suction_valve.mass_ratio" = 1.4
    "discharge_valve.stiffness_ratio" = 2.0

The comparison reports every design's row, the change of mass flow and EER against the
baseline, the lift traces, and the reference method's mechanism check (Bhakta et al. 2012,
section 6, Fig. 12): a suction valve closing nearer bottom dead centre (180 deg) and with
less suction backflow than the baseline.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from reedsim import case as case_mod
from reedsim.studies.evaluate import Outcome
from reedsim.studies.parameters import StudyError, check_key

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

BDC_DEG = 180.0
#: the keys of a study file's [study] table
STUDY_KEYS = ("case", "title")


@dataclass(frozen=True)
class StudyFile:
    path: Path
    title: str
    case: case_mod.Case
    designs: tuple[tuple[str, dict], ...]


def load_study(path: str | Path) -> StudyFile:
    """Read and check a study file; errors name the file and the entry."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text("utf-8"))
    except FileNotFoundError:
        raise StudyError(f"{path}: study file not found") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise StudyError(f"{path}: cannot read study file ({exc})") from None
    head = raw.get("study", {})
    if not isinstance(head, dict):
        raise StudyError(f"{path}: [study]: expected a table (title, case)")
    for key, value in head.items():
        if key not in STUDY_KEYS:
            raise StudyError(f"{path}: study.{key}: unknown key (known keys: "
                             f"{', '.join(STUDY_KEYS)})")
        if not isinstance(value, str):
            raise StudyError(f"{path}: study.{key}: expected a string, got {value!r}")
    designs = raw.get("designs")
    if not isinstance(designs, dict) or len(designs) < 2:
        raise StudyError(f"{path}: [designs]: expected at least two designs (the first is "
                         "the baseline)")
    unknown = set(raw) - {"study", "designs"}
    if unknown:
        raise StudyError(f"{path}: unknown table(s) {', '.join(sorted(unknown))} "
                         "(expected [study] and [designs.<name>])")
    case_name = head.get("case")
    case = case_mod.load(None if case_name is None else path.parent / case_name)
    out = []
    for name, changes in designs.items():
        if not isinstance(changes, dict):
            raise StudyError(f"{path}: designs.{name}: expected a table of KEY = value")
        for key, value in changes.items():
            try:
                check_key(key)
            except StudyError as exc:
                raise StudyError(f"{path}: designs.{name}: {exc}") from None
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise StudyError(f"{path}: designs.{name}.{key}: expected a number")
        out.append((name, {k: float(v) for k, v in changes.items()}))
    return StudyFile(path, str(head.get("title", path.stem)), case, tuple(out))


@dataclass(frozen=True)
class DesignComparison:
    study: StudyFile
    outcomes: tuple[Outcome, ...]

    @property
    def names(self) -> list[str]:
        return [n for n, _ in self.study.designs]

    def rows(self) -> list[dict]:
        base = self.outcomes[0].row
        rows = []
        for (name, changes), o in zip(self.study.designs, self.outcomes, strict=True):
            r = {"design": name, "status": o.status, "changes": changes, "error": o.error}
            r.update(o.row)
            if o.status == "ok" and self.outcomes[0].status == "ok":
                for q in ("mass_flow_kg_s", "eer_btu_per_wh", "shaft_power_w"):
                    r[f"{q}_change_percent"] = 100.0 * (o.row[q] / base[q] - 1.0)
            rows.append(r)
        return rows

    def mechanism(self) -> dict[str, dict]:
        """Per non-baseline design: closing angle nearer BDC, less suction backflow."""
        base = self.outcomes[0]
        out = {}
        for (name, _), o in zip(self.study.designs[1:], self.outcomes[1:], strict=True):
            if o.status != "ok" or base.status != "ok":
                out[name] = {"passed": False, "reason": o.error or base.error}
                continue
            c0, c1 = base.row["suction_close_angle_deg"], o.row["suction_close_angle_deg"]
            b0, b1 = base.row["suction_backflow_kg"], o.row["suction_backflow_kg"]
            nearer = c0 is not None and c1 is not None and abs(c1 - BDC_DEG) < abs(c0 - BDC_DEG)
            out[name] = {"passed": bool(nearer and b1 < b0),
                         "close_angle_deg": [c0, c1], "backflow_kg": [b0, b1],
                         "close_angle_nearer_bdc": bool(nearer),
                         "less_suction_backflow": bool(b1 < b0)}
        return out

    def text(self) -> str:
        lines = [f"{self.study.title}", f"case: {self.study.case.source}"]
        for r in self.rows():
            if r["status"] != "ok":
                lines.append(f"  {r['design']}: failed: {r['error']}")
                continue
            lines.append(
                f"  {r['design']:<36} EER {r['eer_btu_per_wh']:.4f} "
                f"({r.get('eer_btu_per_wh_change_percent', 0.0):+.2f} %), mass flow "
                f"{r['mass_flow_kg_s'] * 1e3:.5f} g/s "
                f"({r.get('mass_flow_kg_s_change_percent', 0.0):+.2f} %), suction closes at "
                f"{_deg(r['suction_close_angle_deg'])}, backflow "
                f"{r['suction_backflow_kg'] * 1e9:.2f} ug, flutter "
                f"{r['suction_flutter_oscillations']}")
        for name, m in self.mechanism().items():
            verdict = "reproduced" if m["passed"] else "NOT reproduced"
            lines.append(f"  mechanism ({name}): {verdict}"
                         + ("" if "close_angle_nearer_bdc" not in m else
                            f" (closing nearer BDC: {m['close_angle_nearer_bdc']}, less "
                            f"suction backflow: {m['less_suction_backflow']})"))
        return "\n".join(lines) + "\n"


def _deg(v) -> str:
    return "-" if v is None else f"{v:.2f} deg"


def run_designs(study, study_file: StudyFile) -> DesignComparison:
    """Evaluate the designs of ``study_file`` in ``study`` (whose case is the file's case)."""
    points = [changes for _, changes in study_file.designs]
    outcomes = study.evaluate(points, chains=[[i] for i in range(len(points))], traces=True)
    return DesignComparison(study_file, tuple(outcomes))
