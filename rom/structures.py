"""Registry of valve structure kinds: how a reed's modes at the port are obtained.

A structure builder takes plain keyword arguments (SI) and returns a :class:`StructureModes`:
the modes referred to the port (docs/interfaces.md "Mode table"), the static point stiffness at the
port and the bending stress per unit modal coordinate. ``reedsim`` picks the builder by the
case's ``structure`` key and fills a :class:`rom.valve.ValveModel` from the result; a new
structure kind is one builder plus one :func:`register_structure` call.

Built in:

* ``"beam"``: mode 1 of a uniform Euler-Bernoulli cantilever (:func:`rom.valve.beam_modes`);
* ``"plate"``: the port modes of a plate-FEM ``StructuralModel`` (duck-typed);
* ``"identified"``: mode 1 from a measured natural frequency and modal mass, with the
  port-mean factor and the stress per unit lift from beam theory when a beam is given.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from rom.errors import ModelError
from rom.valve import ValveMode, beam_modes, modes_from_structural_model


@dataclass(frozen=True)
class StructureModes:
    """What a structure builder gives the valve model."""

    modes: tuple[ValveMode, ...]
    static_stiffness_n_per_m: float | None
    stress_per_modal_coordinate_pa: tuple[float, ...] | None
    info: dict = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class BeamReed:
    """A parametric reed as a uniform cantilever over its port (the "beam" builder's
    arguments)."""

    free_length_m: float
    width_m: float
    thickness_m: float
    youngs_modulus_pa: float
    density_kg_m3: float
    port_center_m: float
    port_diameter_m: float
    damping_ratio: float
    shape: str = "rectangle"


StructureBuilder = Callable[..., StructureModes]
_REGISTRY: dict[str, StructureBuilder] = {}


def register_structure(name: str, builder: StructureBuilder) -> None:
    """Register (or replace) the builder of structure kind ``name``."""
    if not name or not callable(builder):
        raise ModelError(f"structure registry: expected a name and a callable, got {name!r}")
    _REGISTRY[name] = builder


def get_structure(name: str) -> StructureBuilder:
    """The builder of structure kind ``name``; ModelError naming the known kinds otherwise."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ModelError(f"structure {name!r}: expected one of {structure_names()}") from None


def structure_names() -> list[str]:
    return sorted(_REGISTRY)


def beam_structure(**reed) -> StructureModes:
    """Keyword arguments: the fields of :class:`BeamReed`."""
    modes, static, info = beam_modes(**asdict(BeamReed(**reed)))
    return StructureModes(modes, static, (info["stress_per_modal_coordinate_pa"],), info)


def plate_structure(*, structural_model, n_modes: int, damping_ratio: float) -> StructureModes:
    """The first ``n_modes`` port modes of a plate-FEM StructuralModel, its point stiffness
    at the port and the FEM's peak surface von Mises stress per unit modal coordinate
    (None when the model cannot give it)."""
    if structural_model is None:
        raise ModelError("plate structure: needs the plate FEM result (structural_model)")
    modes = modes_from_structural_model(structural_model, n_modes=n_modes,
                                        damping_ratio=damping_ratio)
    static = float(structural_model.static_stiffness_point_n_per_m)
    return StructureModes(modes, static, _plate_modal_stress(structural_model, n_modes))


def _plate_modal_stress(structural, n_modes: int) -> tuple[float, ...] | None:
    indices = structural.port_mode_indices(n_modes)
    try:
        return tuple(float(structural.modal_stress(np.eye(len(indices))[i],
                                                   mode_indices=indices).von_mises_pa)
                     for i in range(len(indices)))
    except (AttributeError, TypeError, ValueError):
        return None


def identified_structure(*, natural_frequency_hz: float, modal_mass_kg: float,
                         port_diameter_m: float, damping_ratio: float,
                         beam: BeamReed | None = None) -> StructureModes:
    """Mode 1 from a measured frequency and modal mass (``phi_port = 1 / sqrt(m)``,
    ``k = omega^2 m``). The port-mean factor eta and the stress per unit lift come from beam
    theory of ``beam`` (eta is within 0.2 % of 1 for a reed over its port, docs/rom.md);
    without a beam, eta = 1 and no stress."""
    if not (natural_frequency_hz > 0 and modal_mass_kg > 0):
        raise ModelError("identified structure: expected natural_frequency_hz > 0 and "
                         "modal_mass_kg > 0")
    phi = 1.0 / np.sqrt(modal_mass_kg)
    eta, stress_per_lift = 1.0, None
    if beam is not None:
        (mode,), _k, info = beam_modes(**asdict(beam))
        eta = mode.gamma_port / (np.pi * port_diameter_m**2 / 4 * mode.phi_port)
        stress_per_lift = info["stress_per_modal_coordinate_pa"] / mode.phi_port
    area = np.pi * port_diameter_m**2 / 4
    mode = ValveMode(natural_frequency_hz, damping_ratio, phi, eta * area * phi, "bending")
    omega = 2 * np.pi * natural_frequency_hz
    stress = None if stress_per_lift is None else (stress_per_lift * phi,)
    return StructureModes((mode,), omega**2 * modal_mass_kg, stress)


register_structure("beam", beam_structure)
register_structure("plate", plate_structure)
register_structure("identified", identified_structure)
