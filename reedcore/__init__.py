"""The core every stage stands on: the error base, atomic file writes, unit conversions.

Layers (docs/architecture.md): ``reedcore`` -> ``geometry`` -> ``fem``, ``cfd`` -> ``rom`` ->
``reedsim``. ``reedcore`` imports nothing of the project.
"""
