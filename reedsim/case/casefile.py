"""Load, validate and freeze a case file (TOML, SI units, unit in every key name).

A :class:`Case` is validated once, at load, and is immutable afterwards. Sections are
frozen dataclasses built from :mod:`reedsim.case.schema`, so ``case.suction_valve.reed.width_m``
reads naturally and ``case.replace({"suction_valve.reed.width_m": 0.009})`` returns a new,
re-validated case.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import sys
from dataclasses import dataclass, field, make_dataclass
from dataclasses import replace as dataclass_replace
from functools import cache
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

from reedcore.atomic import write_text
from reedcore.errors import ReedsimError
from reedsim.case import materials
from reedsim.case.schema import OPTIONAL_SECTIONS, REQUIRED, SECTIONS, VALVES, Key

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


class CaseError(ReedsimError, ValueError):
    """A case file that cannot be used; the message names the file and the key."""


DEFAULT_CASE_NAME = "default_case.toml"

_KIND_WORDS = {float: "a number", int: "an integer", str: "a string", bool: "true or false",
               list: "an array [x, y] of two numbers"}
_CHECK_WORDS = {
    "positive": "a number > 0",
    "nonnegative": "a number >= 0",
    "fraction": "a number in [0, 1]",
    "open_fraction": "a number in (0, 1)" ,
}


def default_case_text() -> str:
    """The embedded default case, with its comments."""
    return resources.files("reedsim").joinpath("data", DEFAULT_CASE_NAME).read_text("utf-8")


@cache
def _section_class(section: str):
    keys = SECTIONS[section]
    fields = [(k.name, Any) for k in keys]
    children = sorted(s.split(".", 1)[1] for s in SECTIONS if s.startswith(section + "."))
    fields += [(c, Any) for c in children]
    name = "".join(p.title() for p in section.replace(".", "_").split("_")) + "Section"
    return make_dataclass(name, fields, frozen=True)


@dataclass(frozen=True)
class Case:
    """A validated, frozen case. Sections are attributes; ``source`` is where it came from."""

    data: MappingProxyType = field(repr=False)
    source: str = "<default>"
    base_dir: Path = field(default_factory=Path.cwd, repr=False)

    def __getattr__(self, name):
        if name in _top_sections():
            return _build(name, self.data)
        raise AttributeError(name)

    def to_dict(self) -> dict:
        """A deep, plain-dict copy (absent optional keys are left out)."""
        return copy.deepcopy(_thaw(self.data))

    def get(self, dotted: str):
        """Value of ``section.key`` (``None`` for an absent optional key)."""
        *path, key = dotted.split(".")
        node = self.data
        for p in path:
            node = node[p]
        return node.get(key)

    def replace(self, changes: dict[str, Any]) -> Case:
        """A new case with ``{"section.key": value}`` changed, validated again."""
        raw = self.to_dict()
        for dotted, value in changes.items():
            *path, key = dotted.split(".")
            node = raw
            for p in path:
                node = node.setdefault(p, {})
            if value is None:
                node.pop(key, None)
            else:
                node[key] = value
        return from_dict(raw, source=self.source, base_dir=self.base_dir)

    def resolve_path(self, name: str) -> Path:
        """A path from the case, relative to the case file's folder."""
        path = Path(name)
        return path if path.is_absolute() else self.base_dir / path

    def hash(self, sections: tuple[str, ...] | None = None) -> str:
        """SHA-256 of the (selected) case values, independent of key order and comments."""
        data = self.to_dict()
        if sections is not None:
            data = {s: _pick(data, s) for s in sections}
        text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)
        return hashlib.sha256(text.encode()).hexdigest()


def _pick(data, dotted):
    node = data
    for p in dotted.split("."):
        node = node.get(p, {})
    return node


@cache
def _top_sections():
    return frozenset(s.split(".")[0] for s in SECTIONS)


def _build(section: str, data):
    node = data
    for p in section.split("."):
        node = node[p]
    cls = _section_class(section)
    values = {k.name: node.get(k.name) for k in SECTIONS[section]}
    for child in cls.__dataclass_fields__:
        if child not in values:
            values[child] = _build(f"{section}.{child}", data)
    return cls(**values)


def _freeze(obj):
    if isinstance(obj, dict):
        return MappingProxyType({k: _freeze(v) for k, v in obj.items()})
    return obj


def _thaw(obj):
    if isinstance(obj, MappingProxyType | dict):
        return {k: _thaw(v) for k, v in obj.items()}
    return obj


def load(path: str | Path | None = None) -> Case:
    """Load and validate a case file; ``None`` gives the embedded default case."""
    if path is None:
        return from_text(default_case_text(), source="<default>", base_dir=Path.cwd())
    path = Path(path)
    try:
        text = path.read_text("utf-8")
    except FileNotFoundError:
        raise CaseError(f"{path}: case file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"{path}: cannot read case file ({exc})") from None
    return from_text(text, source=str(path), base_dir=path.resolve().parent)


def from_text(text: str, *, source: str = "<string>", base_dir: Path | None = None) -> Case:
    """Parse TOML text and validate it."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{source}: not valid TOML ({exc})") from None
    return from_dict(raw, source=source, base_dir=base_dir)


def from_dict(raw: dict, *, source: str = "<dict>", base_dir: Path | None = None) -> Case:
    """Validate a nested dict (as TOML gives) and freeze it with defaults filled in."""
    data = _validate(raw, source)
    _cross_check(data, source, base_dir or Path.cwd())
    return Case(_freeze(data), source, base_dir or Path.cwd())


def _err(source, where, message):
    return CaseError(f"{source}: {where}: {message}")


def _validate(raw: dict, source: str) -> dict:
    if not isinstance(raw, dict):
        raise CaseError(f"{source}: expected a TOML table at the top level")
    raw = _normalise_shorthands(raw)
    out: dict = {}
    for section, keys in SECTIONS.items():
        node = raw
        for p in section.split("."):
            node = node.get(p) if isinstance(node, dict) else None
            if node is None:
                break
        if node is None:
            if section not in OPTIONAL_SECTIONS:
                raise _err(source, f"[{section}]", "missing section")
            node = {}
        if not isinstance(node, dict):
            raise _err(source, f"[{section}]", "expected a table")
        target = out
        for p in section.split("."):
            target = target.setdefault(p, {})
        for key in keys:
            value = _check_key(source, section, key, node.get(key.name))
            if value is not None:
                target[key.name] = value
    _reject_unknown(raw, source, "")
    return out


def _normalise_shorthands(raw: dict) -> dict:
    """``flow = "potential"`` in a valve table means ``[<valve>.flow] backend = "potential"``."""
    raw = copy.deepcopy(raw)
    for valve in VALVES:
        table = raw.get(valve)
        if isinstance(table, dict) and isinstance(table.get("flow"), str):
            table["flow"] = {"backend": table["flow"]}
    return raw


def _reject_unknown(raw: dict, source: str, prefix: str) -> None:
    for name, value in raw.items():
        dotted = f"{prefix}{name}"
        if dotted in SECTIONS:
            if not isinstance(value, dict):
                raise _err(source, f"[{dotted}]", "expected a table")
            known = {k.name for k in SECTIONS[dotted]}
            for key, sub in value.items():
                if key in known:
                    continue
                if f"{dotted}.{key}" in SECTIONS:
                    _reject_unknown({key: sub}, source, f"{dotted}.")
                    continue
                raise _err(source, f"{dotted}.{key}",
                           f"unknown key (known keys: {', '.join(sorted(known))})")
        else:
            parent = prefix.rstrip(".")
            raise _err(source, dotted, "unknown section" + (
                f" in [{parent}]" if parent else
                f" (known sections: {', '.join(sorted(_top_sections()))})"))


def _check_key(source: str, section: str, key: Key, value):
    where = f"{section}.{key.name}"
    if value is None:
        if key.default is not REQUIRED:
            return key.default
        if key.optional:
            return None
        raise _err(source, where, f"missing key (expected {_expected(key)})")
    if isinstance(value, str) and value in key.words:
        return value
    if key.kind is list and isinstance(value, tuple):  # a frozen point, re-validated
        value = list(value)
    if key.kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, key.kind) or (key.kind is not bool and isinstance(value, bool)):
        raise _err(source, where, f"expected {_expected(key)}, got {value!r}")
    if key.kind is list and key.choices:
        return _check_names(source, where, key, value)
    if key.kind is list:
        return _check_point(source, where, value)
    if key.kind is float and not math.isfinite(value):
        raise _err(source, where, f"expected a finite number, got {value!r}")
    if key.choices and value not in key.choices:
        raise _err(source, where, f"expected one of {', '.join(map(repr, key.choices))}, "
                                  f"got {value!r}")
    if key.check and key.kind in (float, int) and not _passes(key.check, value):
        wanted = _expected(key) if key.words else _CHECK_WORDS[key.check]
        raise _err(source, where, f"expected {wanted}, got {value!r}")
    return value


def _check_names(source: str, where: str, key: Key, value) -> tuple[str, ...]:
    """A list of names (kind ``list`` with ``choices``): each one of the choices, once."""
    names = tuple(value)
    for name in names:
        if not isinstance(name, str) or name not in key.choices:
            raise _err(source, where, f"expected a list of {', '.join(map(repr, key.choices))}"
                                      f", got {name!r} in {list(names)!r}")
    if len(set(names)) != len(names):
        raise _err(source, where, f"a name is listed twice in {list(names)!r}")
    return names


def _check_point(source: str, where: str, value) -> tuple[float, float]:
    """An array key (kind ``list``): exactly two finite numbers, frozen as a tuple."""
    if len(value) != 2 or not all(isinstance(v, int | float) and not isinstance(v, bool)
                                  and math.isfinite(v) for v in value):
        raise _err(source, where, f"expected an array [x, y] of two numbers, got {value!r}")
    return (float(value[0]), float(value[1]))


def _passes(check: str, value) -> bool:
    return {
        "positive": value > 0,
        "nonnegative": value >= 0,
        "fraction": 0 <= value <= 1,
        "open_fraction": 0 < value < 1,
    }[check]


def _expected(key: Key) -> str:
    if key.words:
        return " or ".join([_expected(dataclass_replace(key, words=())), *map(repr, key.words)])
    if key.kind is list and key.choices:
        return "an array of names from " + ", ".join(map(repr, key.choices))
    if key.choices:
        return "one of " + ", ".join(map(repr, key.choices))
    if key.check and key.kind in (float, int):
        return _CHECK_WORDS[key.check] + ("" if key.kind is float else " (integer)")
    return _KIND_WORDS[key.kind]


def _cross_check(data: dict, source: str, base_dir: Path) -> None:
    op, comp = data["operating_point"], data["compressor"]
    _check_refrigerant(source, op["refrigerant"])
    if op["condensing_temperature_k"] <= op["evaporating_temperature_k"]:
        raise _err(source, "operating_point.condensing_temperature_k",
                   "expected a condensing temperature above the evaporating temperature")
    liquid = op.get("liquid_temperature_k")
    if liquid is not None and liquid > op["condensing_temperature_k"]:
        raise _err(source, "operating_point.liquid_temperature_k",
                   f"{liquid!r} K is above "
                   f"operating_point.condensing_temperature_k ({op['condensing_temperature_k']!r}"
                   " K): the 'liquid' would be vapour; expected a subcooled or saturated "
                   "liquid (at most the condensing temperature)")
    if (op.get("suction_temperature_k") is not None
            and op["suction_temperature_k"] < op["evaporating_temperature_k"]):
        raise _err(source, "operating_point.suction_temperature_k",
                   "expected superheated suction gas (not below the evaporating temperature)")
    if comp["connecting_rod_m"] <= comp["stroke_m"] / 2:
        raise _err(source, "compressor.connecting_rod_m",
                   "expected a connecting rod longer than the crank radius (stroke_m / 2)")
    for valve in VALVES:
        _check_valve(source, valve, data[valve], base_dir)
    for line in ("suction_line", "discharge_line"):
        trace = data[line].get("pressure_trace_file")
        if trace is not None and not (base_dir / trace).is_file():
            raise _err(source, f"{line}.pressure_trace_file", f"file not found: {trace}")


def _check_material(source: str, name: str, material: dict) -> None:
    """Every material field from the case or its grade; without a grade the elastic fields
    are required and the endurance limit defaults to the generic figure (as before grades)."""
    grade = material.get("grade")
    for key in materials.FIELDS:
        if key in material:
            continue
        if grade is None:
            if key == "endurance_limit_pa":
                material[key] = materials.GENERIC_ENDURANCE_LIMIT_PA
                continue
            raise _err(source, f"{name}.material.{key}", "missing key (expected a number > 0, "
                       "or a grade = one of " + ", ".join(map(repr, materials.GRADES)) + ")")
        if materials.grade(grade).value(key) is None:
            raise _err(source, f"{name}.material.{key}",
                       f"missing key: grade {grade!r} has no published {key} in reedsim's "
                       f"table (reedsim/case/materials.py); give the value from the grade's "
                       f"datasheet")


def _check_valve(source: str, name: str, valve: dict, base_dir: Path) -> None:
    _check_material(source, name, valve["material"])
    reed, port = valve["reed"], valve["port"]
    if valve["structure"] == "identified":
        for key in ("identified_natural_frequency_hz", "identified_modal_mass_kg"):
            if key not in valve:
                raise _err(source, f"{name}.{key}",
                           "missing key (structure = 'identified' needs it)")
    stop = valve.get("stop_lift_m")
    if stop is not None and stop <= 0:
        raise _err(source, f"{name}.stop_lift_m",
                   f"expected a stop above the seat (a lift > 0 m), got {stop!r}")
    if ("clamp_point_1" in reed) != ("clamp_point_2" in reed):
        raise _err(source, f"{name}.reed.clamp_point_2", "expected both clamp_point_1 and "
                   "clamp_point_2 (the clamp line's two ends) or neither")
    if reed["shape"] == "file":
        if "file" not in reed:
            raise _err(source, f"{name}.reed.file", "missing key (shape = 'file' needs a file)")
        if not (base_dir / reed["file"]).is_file():
            raise _err(source, f"{name}.reed.file", f"file not found: {reed['file']}")
        return
    for key in ("free_length_m", "width_m"):
        if key not in reed:
            raise _err(source, f"{name}.reed.{key}",
                       f"missing key (expected a number > 0 for shape = {reed['shape']!r})")
    if reed["shape"] == "necked_tongue":
        for key in ("neck_width_m", "neck_length_m"):
            if key not in reed:
                raise _err(source, f"{name}.reed.{key}", "missing key (needed by 'necked_tongue')")
        if reed["neck_width_m"] >= reed["width_m"]:
            raise _err(source, f"{name}.reed.neck_width_m", "expected a neck narrower than width_m")
    d, xc = port["diameter_m"], port["center_from_clamp_m"]
    if d >= reed["width_m"]:
        raise _err(source, f"{name}.port.diameter_m",
                   f"expected a port narrower than the reed (width_m = {reed['width_m']}), got {d}")
    tip = reed["free_length_m"] - (reed["width_m"] / 2 if reed["shape"] != "rectangle" else 0)
    if xc - d / 2 <= 0 or xc + d / 2 >= reed["free_length_m"] or (
        xc > tip and math.hypot(0, xc - tip) + d / 2 >= reed["width_m"] / 2
    ):
        raise _err(source, f"{name}.port.center_from_clamp_m",
                   "expected the port to lie under the reed, clear of the clamp line and the tip")


@cache
def _known_fluids() -> frozenset[str]:
    """CoolProp's fluid names and aliases (cached on disk: importing CoolProp takes seconds)."""
    from importlib import metadata

    from rom._cache import cache_dir

    try:
        version = metadata.version("CoolProp")
    except metadata.PackageNotFoundError:  # pragma: no cover
        version = "unknown"
    path = cache_dir() / "coolprop" / f"fluids-{version}.json"
    try:
        return frozenset(json.loads(path.read_text()))
    except (OSError, ValueError):
        pass
    from CoolProp import CoolProp as CP

    names = set(CP.get_global_param_string("FluidsList").split(","))
    for name in list(names):
        for alias in CP.get_fluid_param_string(name, "aliases").split(","):
            if alias:
                names.add(alias)
    names = sorted(n.upper() for n in names)
    try:
        write_text(path, json.dumps(names))
    except OSError:
        pass
    return frozenset(names)


_TRUSTED_FLUIDS: frozenset[str] = frozenset()


def trust_refrigerants(names) -> None:
    """Accept the refrigerant ``names`` in this process without checking them against
    CoolProp's fluid list (whose first reading imports CoolProp, 3-4 s): for a process that
    loads only a case it knows, e.g. the kernel-compile child of ``reedsim run``, which
    loads the embedded case."""
    global _TRUSTED_FLUIDS
    _TRUSTED_FLUIDS = _TRUSTED_FLUIDS | frozenset(str(n).upper() for n in names)


def _check_refrigerant(source: str, name: str) -> None:
    if name.upper() in _TRUSTED_FLUIDS:
        return
    if name.upper() not in _known_fluids():
        raise _err(source, "operating_point.refrigerant",
                   f"unknown refrigerant {name!r} (expected a CoolProp fluid name such as "
                   "'R600a', 'R134a', 'R290')")
