"""[<valve>.flow] turbulence, mesh_level and inlet (issue 11 item 4): read in
reedsim/case/settings.py, defaults per backend, and part of the flow stage's cache key."""

from __future__ import annotations

import pytest

from reedsim import case as casemod
from reedsim.case.casefile import CaseError
from reedsim.case.settings import flow_settings
from reedsim.pipeline.stages import flow_key
from tests.integration.cases import case_text


def _case(backend: str, **keys):
    text = case_text()
    head, sep, tail = text.partition("[suction_valve.flow]\n")
    assert sep, "the coarse case has a [suction_valve.flow] table"
    tail = tail.replace('backend = ', f'backend = "{backend}"\n#', 1)
    extra = "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in keys.items())
    return casemod.from_text(head + sep + extra + tail)


def _settings(backend, **keys):
    return flow_settings(_case(backend, **keys), "suction", reed_width_m=0.009)


def test_openfoam_defaults_plenum_sst_level_1_and_keys_the_version():
    s = _settings("openfoam")
    assert (s.inlet, s.turbulence, s.mesh_level) == ("plenum", "kOmegaSST", 1)
    assert s.solver_version  # "v1912", or "not installed" without OpenFOAM
    assert "solver_version" in s.key_parts()


def test_other_backends_default_to_developed_and_ignore_the_openfoam_keys():
    s = _settings("navier_stokes", turbulence="laminar", mesh_level=3)
    assert (s.inlet, s.turbulence, s.mesh_level, s.solver_version) == (
        "developed", None, None, None)
    # keys the backend does not read do not split its cache
    assert flow_key(s) == flow_key(_settings("navier_stokes"))


@pytest.mark.parametrize(("keys", "other"), [
    ({"turbulence": "laminar"}, {}),
    ({"mesh_level": 2}, {}),
    ({"inlet": "developed"}, {}),
])
def test_each_openfoam_key_changes_the_flow_cache_key(keys, other):
    assert flow_key(_settings("openfoam", **keys)) != flow_key(_settings("openfoam", **other))


def test_inlet_plenum_is_passed_to_every_backend():
    assert _settings("navier_stokes", inlet="plenum").inlet == "plenum"


@pytest.mark.parametrize(("key", "value"), [("mesh_level", 4), ("turbulence", "kEpsilon"),
                                            ("inlet", "nozzle")])
def test_bad_values_name_the_key(key, value):
    with pytest.raises(CaseError, match=key):
        _case("openfoam", **{key: value})


def test_solve_flow_passes_the_keys_and_keeps_one_section_fallback(monkeypatch):
    """The pipeline hands turbulence, mesh_level and the inlet to cfd.flow_table and leaves the
    section fallback (a backend that cannot solve the case's section) to it."""
    import cfd
    from reedsim.pipeline import stages

    seen = {}

    def fake_table(backend, **kwargs):
        seen.update(kwargs, backend=backend)
        raise RuntimeError("stop here")

    monkeypatch.setattr(cfd, "flow_table", fake_table)
    with pytest.raises(RuntimeError, match="stop here"):
        stages.solve_flow(_settings("openfoam", mesh_level=2, turbulence="laminar"))
    assert seen["backend"] == "openfoam" and seen["section"] == "axisymmetric"
    assert (seen["turbulence"], seen["mesh_level"]) == ("laminar", 2)
    assert seen["section_options"] == {"inlet": "plenum"}
    seen.clear()
    with pytest.raises(RuntimeError):
        stages.solve_flow(_settings("potential"))  # planar-only backend, axisymmetric case
    assert seen["section"] == "axisymmetric" and seen["section_options"] is None
    assert "turbulence" not in seen and "mesh_level" not in seen


def test_a_new_openfoam_mesh_generation_changes_the_flow_cache_key(monkeypatch):
    """The cache key holds the mesh generation (cfd.openfoam.MESH_VERSION) with the OpenFOAM
    version: tables solved on the gmsh meshes of before are not read back for the structured
    block meshes (session 5, issue 11)."""
    import cfd.openfoam as of

    monkeypatch.setattr(of, "openfoam_version", lambda: "v1912")
    s = _settings("openfoam")
    assert s.solver_version == f"v1912 mesh {of.MESH_VERSION}"
    monkeypatch.setattr(of, "MESH_VERSION", "other")
    assert flow_key(_settings("openfoam")) != flow_key(s)


def _axisymmetric_potential_case(backend: str, value: str | None):
    text = case_text()
    head, sep, tail = text.partition("[suction_valve.flow]\n")
    tail = tail.replace('backend = ', f'backend = "{backend}"\n#', 1)
    extra = "" if value is None else f"axisymmetric_potential = {value}\n"
    return casemod.from_text(head + sep + extra + tail)


def test_axisymmetric_potential_is_opt_in_and_keeps_the_keys_of_before():
    # [<valve>.flow] axisymmetric_potential (issue 11 item 6): absent or false, the potential
    # table is the planar section + 2D -> 3D rule with the flow key and case hash of before
    absent = _axisymmetric_potential_case("potential", None)
    off = flow_settings(_axisymmetric_potential_case("potential", "false"), "suction",
                        reed_width_m=0.009)
    base = flow_settings(absent, "suction", reed_width_m=0.009)
    assert not base.opt_in_section and "opt_in_section" not in base.key_parts()
    assert flow_key(off) == flow_key(base)
    on = flow_settings(_axisymmetric_potential_case("potential", "true"), "suction",
                       reed_width_m=0.009)
    assert on.opt_in_section and flow_key(on) != flow_key(base)
    # other backends ignore it (their keys do not split)
    ns = _axisymmetric_potential_case("navier_stokes", "true")
    assert not flow_settings(ns, "suction", reed_width_m=0.009).opt_in_section
    with pytest.raises(CaseError, match="axisymmetric_potential"):
        _axisymmetric_potential_case("potential", '"yes"')
