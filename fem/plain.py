""":class:`StructuralModel` (mode table and stored fields) as plain data and back.

``model_to_plain`` returns a tree of numbers, strings, lists and numpy arrays
(:mod:`reedcore.plain`); ``model_from_plain`` checks every field's type and shape (and that
the dof vectors, curvatures and mode table agree in size) before it builds the model. Used by
the stage cache, which must not run code when it reads an entry.
"""

from __future__ import annotations

from fem.elements import ELEMENTS
from fem.fields import PlateFields
from fem.model import MODE_TYPES, Mode, StructuralModel
from reedcore import plain as p

__all__ = ["model_from_plain", "model_to_plain"]

_MODE_FIELDS = ("frequency_hz", "phi_port", "gamma_port", "mode_type", "port_area_m2")
_FIELD_SCALARS = ("length_scale_m", "thickness_m", "youngs_modulus_pa", "poisson_ratio")
_FIELD_ARRAYS = ("points_m", "triangles", "mode_dofs", "static_dofs", "sample_points_m",
                 "modal_curvature", "static_curvature")


def _optional_float(value):
    return None if value is None else float(value)


def model_to_plain(model: StructuralModel) -> dict:
    fields = model.fields
    return {
        "modes": [{"frequency_hz": float(m.frequency_hz), "phi_port": float(m.phi_port),
                   "gamma_port": float(m.gamma_port), "mode_type": m.mode_type,
                   "port_area_m2": _optional_float(m.port_area_m2)} for m in model.modes],
        "port_area_m2": float(model.port_area_m2),
        "static_stiffness_point_n_per_m": float(model.static_stiffness_point_n_per_m),
        "static_stiffness_port_n_per_m": float(model.static_stiffness_port_n_per_m),
        "total_mass_kg": float(model.total_mass_kg),
        "element": model.element,
        "ndofs": int(model.ndofs),
        "port_center_m": [float(v) for v in model.port_center_m],
        "fields": None if fields is None else {
            "element": fields.element,
            **{k: float(getattr(fields, k)) for k in _FIELD_SCALARS},
            **{k: getattr(fields, k) for k in _FIELD_ARRAYS}},
    }


def _mode(tree, where) -> Mode:
    def f(name):
        return p.field(tree, name, where)

    kind = p.string(f("mode_type"), f"{where}.mode_type")
    if kind not in MODE_TYPES:
        raise p.PlainDataError(f"{where}.mode_type: expected one of {MODE_TYPES}, got {kind!r}")
    return Mode(p.number(f("frequency_hz"), f"{where}.frequency_hz"),
                p.number(f("phi_port"), f"{where}.phi_port"),
                p.number(f("gamma_port"), f"{where}.gamma_port"), kind,
                p.number(f("port_area_m2"), f"{where}.port_area_m2", optional=True))


def _element(value, where) -> str:
    name = p.string(value, where)
    if name not in ELEMENTS:
        raise p.PlainDataError(f"{where}: expected one of {sorted(ELEMENTS)}, got {name!r}")
    return name


def _fields(tree, n_modes: int, where: str) -> PlateFields:
    def f(name):
        return p.field(tree, name, where)

    points = p.array(f("points_m"), f"{where}.points_m", shape=(None, 2))
    triangles = p.indices(f("triangles"), f"{where}.triangles", size=len(points),
                          shape=(None, 3))
    mode_dofs = p.array(f("mode_dofs"), f"{where}.mode_dofs", shape=(None, n_modes))
    samples = p.array(f("sample_points_m"), f"{where}.sample_points_m", shape=(None, 2))
    n_dofs, n_samples = mode_dofs.shape[0], samples.shape[0]
    return PlateFields(
        points_m=points, triangles=triangles, element=_element(f("element"), f"{where}.element"),
        **{k: p.number(f(k), f"{where}.{k}") for k in _FIELD_SCALARS},
        mode_dofs=mode_dofs,
        static_dofs=p.array(f("static_dofs"), f"{where}.static_dofs", shape=(n_dofs, 2)),
        sample_points_m=samples,
        modal_curvature=p.array(f("modal_curvature"), f"{where}.modal_curvature",
                                shape=(n_modes, 3, n_samples)),
        static_curvature=p.array(f("static_curvature"), f"{where}.static_curvature",
                                 shape=(2, 3, n_samples)),
    )


def model_from_plain(tree, where: str = "modes") -> StructuralModel:
    def f(name):
        return p.field(tree, name, where)

    modes = tuple(_mode(m, f"{where}.modes[{i}]")
                  for i, m in enumerate(p.sequence(f("modes"), f"{where}.modes")))
    if not modes:
        raise p.PlainDataError(f"{where}.modes: expected at least one mode")
    fields = f("fields")
    return StructuralModel(
        modes=modes,
        port_area_m2=p.number(f("port_area_m2"), f"{where}.port_area_m2"),
        static_stiffness_point_n_per_m=p.number(f("static_stiffness_point_n_per_m"),
                                                f"{where}.static_stiffness_point_n_per_m"),
        static_stiffness_port_n_per_m=p.number(f("static_stiffness_port_n_per_m"),
                                               f"{where}.static_stiffness_port_n_per_m"),
        total_mass_kg=p.number(f("total_mass_kg"), f"{where}.total_mass_kg"),
        element=_element(f("element"), f"{where}.element"),
        ndofs=p.integer(f("ndofs"), f"{where}.ndofs", minimum=1),
        port_center_m=p.numbers(f("port_center_m"), f"{where}.port_center_m", length=2),
        fields=None if fields is None else _fields(fields, len(modes), f"{where}.fields"),
    )
