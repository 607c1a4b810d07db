"""Unit conversions at the boundary: everything inside reedsim is SI.

A length unit named in a CAD file (or by the case's ``file_unit``) is converted here, once,
when the file is read; EER is the one non-SI figure reedsim reports, and its factor is here.
"""

from __future__ import annotations

#: metres per length unit (CAD files: DXF $INSUNITS, STEP units, the case's file_unit)
LENGTH_UNITS_M = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "in": 0.0254, "ft": 0.3048}

#: 1 W = 3.412142 Btu/h (ASHRAE Handbook, Fundamentals, ch. 38), so EER = 3.412142 COP
BTU_PER_WH = 3.412142
