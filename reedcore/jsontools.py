"""Plain-JSON conversion shared by every writer of results (NaN and inf become ``null``)."""

from __future__ import annotations

import math


def jsonable(obj):
    """Plain JSON types (dicts, lists, numbers, strings); NaN and inf become ``None``."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if hasattr(obj, "tolist"):
        return jsonable(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj

