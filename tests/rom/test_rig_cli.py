"""``reedsim rig simulate`` and ``reedsim rig identify`` in-process (STYLE.md: thin CLI).

The identify round trip uses a synthetic step response of the linear reed (see
test_identify.py for the reference): the CLI must return the same figures as the library,
in SI after converting ``time_ms`` and ``lift_mm``, and a fragment that the case accepts.
"""

import json
from dataclasses import replace

import numpy as np
import pytest

from reedsim import case as casemod
from reedsim.cli import main
from reedsim.pipeline import build
from rom.flow import ValveFlow
from rom.identify import identify_response
from rom.rig import ConstantOpening, RigInputs, simulate_rig


def test_rig_simulate_writes_traces_and_plot(tmp_path, capsys):
    out = tmp_path / "rig"
    code = main(["rig", "simulate", "--duration-s", "0.14", "--supply-pressure-pa", "8000",
                 "--json", "--out", str(out)])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["supply_pressure_pa"] == 8000.0
    assert summary["pulses"][0]["flutter_peaks"] >= 3
    data = np.genfromtxt(out / "rig_traces.csv", delimiter=",", names=True)
    assert data["time_s"][-1] == pytest.approx(0.14, rel=1e-12)
    assert data["lift_m"].max() == pytest.approx(summary["peak_lift_m"], rel=1e-6)
    assert (out / "rig.png").stat().st_size > 10000


def test_rig_simulate_constant_supply_text(capsys):
    code = main(["rig", "simulate", "--constant", "--duration-s", "0.1",
                 "--manifold-volume-m3", "7e-6"])
    assert code == 0
    assert "dp - lift phase" in capsys.readouterr().out


def test_rig_identify_round_trip_and_fragment(default_case, tmp_path, capsys):
    v = build.valve_from_case(default_case, "suction")
    x = np.linspace(0, 3e-3, 5)
    v = replace(v, flow=ValveFlow(x, np.zeros(5), np.full(5, v.port_area_m2), v.port_area_m2))
    res = simulate_rig(RigInputs(v, 0.0, ConstantOpening(1e-6), 0.0, duration_s=0.08,
                                 pressure_trace=(np.array([0.0, 1.0]), np.full(2, 5e3)),
                                 relative_tolerance=1e-9))
    path = tmp_path / "step.csv"
    rows = np.column_stack([res.time_s * 1e3, res.lift_m * 1e3])
    path.write_text("# probe: capacitive\ntime_ms,lift_mm\n"
                    + "\n".join(f"{a:.9g},{b:.9g}" for a, b in rows) + "\n")
    frag = tmp_path / "fragment.toml"
    code = main(["rig", "identify", str(path), "--kind", "step", "--static-stiffness-n-per-m",
                 str(v.modal_stiffness_n_per_m), "--json", "--out", str(frag)])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    ref = identify_response(res.time_s, res.lift_m, kind="step")
    # same fit up to the 9-digit CSV rounding
    assert out["natural_frequency_hz"] == pytest.approx(ref.natural_frequency_hz, rel=1e-6)
    assert out["damping_ratio"] == pytest.approx(v.modes[0].damping_ratio, rel=1e-3)
    assert out["modal_mass_kg"] == pytest.approx(v.modal_mass_kg, rel=1e-3)
    for key in ("natural_frequency_uncertainty_hz", "damping_ratio_uncertainty"):
        assert out[key] >= 0
    values = casemod.tomllib.loads(frag.read_text())
    changed = casemod.load().replace({
        "suction_valve.damping_ratio": values["suction_valve"]["damping_ratio"],
        **{f"rig.{k}": val for k, val in values["rig"].items()}})
    assert changed.rig.identified_modal_mass_kg == pytest.approx(v.modal_mass_kg, rel=1e-3)
    from reedsim.case.settings import rig_settings

    on_rig = build.rig_valve(rig_settings(changed), build.valve_from_case(changed, "suction"))
    assert on_rig.modal_mass_kg == pytest.approx(v.modal_mass_kg, rel=1e-3)
    assert on_rig.eta == pytest.approx(v.eta, rel=1e-12)


@pytest.mark.parametrize(("text", "message"), [
    ("time,lift_mm\n", "no unit in the name"),
    ("time_s,volts\n0,1\n", "missing column.*lift_m"),
    ("time_s,lift_mm\n0,1\n0,2\n", "row 3.*not increasing"),
    ("time_s,lift_mm\n" + "".join(f"{i * 1e-4},{0.1 * i}\n" for i in range(10)), "too short"),
])
def test_rig_identify_bad_csv(tmp_path, capsys, text, message):
    import re

    path = tmp_path / "bad.csv"
    path.write_text(text)
    assert main(["rig", "identify", str(path)]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err), err
