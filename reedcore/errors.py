"""The base of every error reedsim raises on purpose.

Each stage subclasses it (``GeometryError``, ``FEMError``, ``FlowError``, ``ModelError``, ...);
the command line turns any of them into one line on stderr and exit code 2.
"""

from __future__ import annotations


class ReedsimError(Exception):
    """Base of every error raised on purpose by reedsim."""
