"""Case files of the end-to-end tests: the default case at coarse settings, and variants.

The coarse settings (1 mm triangles, 0.5 mm near the clamp and the port; 4 plate modes;
6 lifts per flow table) keep one cold run near 10-20 s; they are the only difference from the
embedded default case, so a change to the default case shows up here too.
"""

from __future__ import annotations

import re
from pathlib import Path

from reedsim.case import default_case_text

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
STEP_REED = DATA / "cad" / "reed.step"
EXPECTED = DATA / "integration" / "expected.json"

COARSE = {
    "mesh": {"element_size_m": 0.001, "refined_size_m": 0.0005},
    "fem": {"modes": 4},
    "flow": {"lifts": 6},
}


def _toml_value(v) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(v)


def case_text(*, speed_hz: float | None = None, suction_file: Path | None = None,
              coarse: bool = True) -> str:
    """The default case text with coarse stage settings, a speed or a CAD suction reed."""
    text = default_case_text()
    if speed_hz is not None:
        text, n = re.subn(r"(?m)^speed_hz = [0-9.eE+-]+", f"speed_hz = {speed_hz!r}", text)
        assert n == 1
    if suction_file is not None:
        head, sep, tail = text.partition("[suction_valve.reed]\n")
        line = f'shape = "file"\nfile = {_toml_value(str(suction_file))}'
        tail = tail.replace('shape = "tongue"', line, 1)
        text = head + sep + tail
    if coarse:
        for valve in ("suction_valve", "discharge_valve"):
            backend = re.search(rf'(?ms)^\[{valve}\].*?^flow = "(\w+)"', text).group(1)
            text = re.sub(rf'(?ms)(^\[{valve}\].*?)^flow = "\w+"[^\n]*\n', r"\1", text, count=1)
            text += "\n"
            for section, values in COARSE.items():
                text += f"[{valve}.{section}]\n"
                if section == "flow":
                    text += f'backend = "{backend}"\n'
                text += "".join(f"{k} = {_toml_value(v)}\n" for k, v in values.items())
    return text


def write_case(path: Path, **kwargs) -> Path:
    path.write_text(case_text(**kwargs), encoding="utf-8")
    return path
