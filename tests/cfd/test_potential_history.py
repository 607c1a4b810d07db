"""Issue 17 item 2: a potential-flow table is a pure function of its input.

The backend once kept a module-global warm start (keyed by section name and wall counts), so a
table's last digits depended on what had been solved before it. Now every lift starts from the
fixed list of starts of ``cfd.free_streamline.solve_sides``: the same table solved cold, after
other tables (other valve, other lifts, another set-up), and lift by lift in reverse order must
be bit-identical (no tolerance: any difference is history).
"""

import numpy as np

from cfd import flow_table

SUCTION = dict(port_diameter_m=6.5e-3, reed_width_m=9e-3, seat_land_width_m=5e-4)
DISCHARGE = dict(port_diameter_m=4.5e-3, reed_width_m=6.5e-3, seat_land_width_m=4e-4)


def _table(**kw):
    args = {**SUCTION, "section": "planar", "lift_count": 6, **kw}
    return flow_table("potential", **args)


def _arrays(t):
    return np.concatenate([t.lift_m, t.effective_flow_area_m2, t.effective_force_area_m2])


def test_table_is_bit_identical_whatever_was_solved_before():
    cold = _arrays(_table())
    # other solves in between: another valve, a stop, other lifts
    flow_table("potential", **DISCHARGE, section="planar", stop_lift_m=1e-3, lift_count=7)
    _table(lifts_m=np.linspace(0.0, 3.1e-3, 8))
    after = _arrays(_table())
    assert np.array_equal(cold, after)


def test_lift_by_lift_in_another_order_is_bit_identical():
    whole = _table()
    lifts = whole.lift_m[1:]
    ef, fe = {}, {}
    for h in lifts[::-1]:  # largest first, each lift a table of its own
        one = _table(lifts_m=[h])
        ef[h], fe[h] = one.effective_flow_area_m2[1], one.effective_force_area_m2[1]
    assert np.array_equal(whole.effective_flow_area_m2[1:], [ef[h] for h in lifts])
    assert np.array_equal(whole.effective_force_area_m2[1:], [fe[h] for h in lifts])
