"""Free-streamline backend on the canonical 2D jets, through the same code path as the reed.

References: Kirchhoff (1869) / Helmholtz (1868) slot in a plane wall, Cc = pi/(pi+2); Borda's
re-entrant mouthpiece, Cc = 1/2 (Batchelor, An Introduction to Fluid Dynamics, sec. 6.13;
Milne-Thomson, Theoretical Hydrodynamics, ch. XI), both from
tests/data/reference/free_streamline.csv; von Mises (1917), slot in a channel of finite width
(Z. VDI 61, 447-452), formula in cfd.canonical.von_mises_slot_cc.
"""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

import cfd.free_streamline as fs
from cfd.canonical import borda_mouthpiece, slot_in_channel, von_mises_slot_cc
from cfd.potential import solve_section

REFERENCE = Path(__file__).parents[1] / "data" / "reference" / "free_streamline.csv"


def _reference(prefix):
    with REFERENCE.open() as fh:
        for row in csv.DictReader(fh):
            if row["case"].startswith(prefix):
                return float(row["contraction_coefficient"])
    raise KeyError(prefix)


def _cc(section):
    sol = solve_section(section)
    return sol.jet_width * sol.half_factor / section.lift_m, sol


def test_slot_in_infinite_wall():
    # a channel 200 times the slot: von Mises' correction to the infinite wall is ~1e-5
    # relative, far inside the 0.5 % the issue asks for
    cc, _ = _cc(slot_in_channel(0.005))
    assert cc == pytest.approx(_reference("slot"), rel=5e-3)
    assert cc == pytest.approx(math.pi / (math.pi + 2.0), rel=1e-4)  # what we actually reach


def test_borda_mouthpiece():
    # finite reservoir of half-width B = 1000 (a + t): the momentum balance with a stagnant
    # bottom gives Cc = 1/2 + Cc^2 (a + t) / (2 B); the pocket beside the tube is not quite
    # stagnant, hence 1e-5 on that finer check
    section = borda_mouthpiece(reservoir_ratio=1000.0)
    cc, _ = _cc(section)
    assert cc == pytest.approx(_reference("Borda"), rel=5e-3)
    finite = 0.5
    for _ in range(20):
        finite = 0.5 + finite**2 / 2000.0
    assert cc == pytest.approx(finite, rel=1e-5)


@pytest.mark.parametrize("ratio", [0.2, 0.5, 0.8])
def test_von_mises_slot_in_channel(ratio):
    # non-canonical published case: the solver knows no formula, only the polygon; 1e-9 is the
    # quadrature accuracy reached with the default rule (see the convergence test)
    cc, _ = _cc(slot_in_channel(ratio))
    assert cc == pytest.approx(von_mises_slot_cc(ratio), rel=1e-9)


def test_von_mises_quadrature_convergence(monkeypatch):
    """Error against von Mises (n = 0.3) falls exponentially with the Gauss points per panel."""
    ref = von_mises_slot_cc(0.3)
    nodes = np.array([2, 3, 4, 5, 6])
    errors = []
    for n in nodes:
        monkeypatch.setattr(fs, "_NODES", int(n))
        cc, _ = _cc(slot_in_channel(0.3))
        errors.append(abs(cc / ref - 1.0))
    slope = np.polyfit(nodes, np.log(errors), 1)[0]
    assert slope < -2.0  # observed about -3.7: each extra point gains a factor ~ 40
    assert errors[-1] < 1e-8


def test_slot_momentum_balance_matches_wall_pressure():
    # pressure integrated over the plate = inlet momentum and pressure minus jet momentum;
    # two independent routes through the solution, equal to round-off of the quadrature
    _, sol = _cc(slot_in_channel(0.4))
    e_in = np.exp(1j * sol.side_a.walls[0].angle)
    pressure = (sol.wall_pressure_force() * np.conj(e_in)).real
    momentum = (sol.momentum_force() * np.conj(e_in)).real
    assert pressure == pytest.approx(momentum, rel=1e-9)


def test_free_streamline_starts_at_corner_and_leaves_with_the_jet_width():
    section = slot_in_channel(0.3)
    cc, sol = _cc(section)
    z = sol.free_streamline("a", reach=12.0)
    assert abs(z[0] - sol.side_a.end) == pytest.approx(0.0, abs=1e-12)
    # far downstream the free line is parallel to the axis at the jet half-width
    assert abs(z[-1].real) == pytest.approx(cc * section.lift_m, rel=1e-3)


def test_jet_running_into_a_wall_is_refused():
    # a lid over the slot that the jet (half-width 0.61 a) would hit: reattachment is not
    # modelled, so the solve must refuse rather than return a table
    from cfd.errors import FlowError
    from geometry.sections import FlowSection

    a, b, t, lid = 1.0, 5.0, 0.05, 3.0
    verts = [(0, -10), (b, -10), (b, 0), (a, 0), (a, t), (b, t), (b, lid), (0.4 * a, lid),
             (0.4 * a, 2 * lid), (0, 2 * lid)]
    tags = ("inlet", "wall", "wall", "wall", "wall", "wall", "wall", "wall", "outlet",
            "symmetry")
    section = FlowSection("planar", a, 2 * b, 0.0, 0.0, np.array(verts, dtype=float), tags,
                          (3,), name="slot_under_lid")
    with pytest.raises(FlowError, match="meets edge 6"):
        solve_section(section)
