"""Roles beyond particles: moving and floating bodies (recorded with their mass
properties, not writable yet: case schema 1 reserves /bodies), Lennard-Jones planes and
inlet zones as the scene records them before write_case resolves them into the /planes
and /inlets of docs/formats.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .geometry import Geometry
from .massprops import MassProperties


@dataclass
class Body:
    name: str
    geometry: Geometry
    motion: str  # "floating" or "moving"
    layers: int
    mass_properties: MassProperties
    constraints: dict = field(default_factory=dict)


@dataclass
class LJPlane:
    name: str
    point: np.ndarray
    normal: np.ndarray  # unit, into the fluid


@dataclass
class InletSpec:
    """An inlet as given: the zone's corners, direction and imposed flags, and either a
    velocity table (t, ux, uy, uz) or a discharge table (t, Q) with an optional wetted
    area (None: from the fluid in the generation half at write time)."""

    name: str
    box_min: np.ndarray
    box_max: np.ndarray
    direction: np.ndarray
    imposed: np.ndarray
    velocity_table: np.ndarray | None = None
    discharge_table: np.ndarray | None = None
    wetted_area: float | None = None


def unsupported_message(kind: str, name: str) -> str:
    return (
        f"{kind} {name!r} is not supported by the v1 solver yet (case schema version 1 "
        "reserves /bodies and /motions); remove it from the scene to write a case"
    )
