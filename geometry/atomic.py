"""Deprecated alias of :mod:`reedcore.atomic` (kept for one release)."""

from reedcore.atomic import atomic_path, write_bytes, write_text

__all__ = ["atomic_path", "write_bytes", "write_text"]
