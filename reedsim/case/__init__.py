"""The case: its schema, loading and validation, and the translation into stage settings.

- :mod:`reedsim.case.schema`: every key (type, unit, default, meaning); docs/case.md is
  generated from it.
- :mod:`reedsim.case.casefile`: load, validate and freeze a case file (:class:`Case`).
- :mod:`reedsim.case.settings`: the one translation of a validated case into the frozen
  settings of each stage (the stage's whole input and, hashed, its cache key). Nothing else in
  reedsim reads case sections.
"""

from reedsim.case.casefile import (
    DEFAULT_CASE_NAME,
    Case,
    CaseError,
    default_case_text,
    from_dict,
    from_text,
    load,
    tomllib,
)

__all__ = ["DEFAULT_CASE_NAME", "Case", "CaseError", "default_case_text", "from_dict",
           "from_text", "load", "tomllib"]
