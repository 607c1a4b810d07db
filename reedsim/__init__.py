"""reedsim: reed valves of reciprocating refrigeration compressors, from CAD to EER."""

from reedsim._version import __version__

__all__ = ["__version__"]
