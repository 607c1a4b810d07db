"""Remake expected.json: EER and mass flow of the coarse end-to-end cases, both routes.

Run from the repository root: ``/work/venv/bin/python tests/data/integration/make_expected.py``
(uses a throw-away stage cache, so nothing cached can leak into the pins).
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT))

from reedsim import __version__, pipeline  # noqa: E402
from reedsim.case import load  # noqa: E402
from reedsim.pipeline.cache import StageCache  # noqa: E402
from tests.integration.cases import EXPECTED, STEP_REED, write_case  # noqa: E402

KEYS = ("eer_btu_per_wh", "mass_flow_kg_s", "cop", "cooling_capacity_w")


def main() -> None:
    out = {"_made_by": f"tests/data/integration/make_expected.py, reedsim {__version__}"}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cases = {"coarse_default": write_case(tmp / "coarse.toml"),
                 "coarse_step": write_case(tmp / "step.toml", suction_file=STEP_REED)}
        for name, path in cases.items():
            ctx = pipeline.Context(cache=StageCache(tmp / "cache", enabled=False))
            result = pipeline.compute(load(path), ctx=ctx)
            out[name] = {route: {k: float(result.cycles.results[route].figures[k]) for k in KEYS}
                         for route in pipeline.ROUTES}
    EXPECTED.write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")
    sys.stdout.write(EXPECTED.read_text())


if __name__ == "__main__":
    main()
