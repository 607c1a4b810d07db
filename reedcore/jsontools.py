"""Plain-JSON conversion shared by every writer of results (NaN and inf become ``null``)."""

from __future__ import annotations

import math


def jsonable(obj):
    """Plain JSON types (dicts, lists, numbers, strings); NaN and inf become ``None``."""
    kind = type(obj)
    if kind is float:  # the common leaf first (numpy floats, a float subclass, go on below)
        return obj if math.isfinite(obj) else None
    if kind is int or kind is str or obj is None or kind is bool:
        return obj
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if hasattr(obj, "tolist"):
        return jsonable(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj

