"""Roles the scene can describe but case schema version 1 cannot carry yet: moving and
floating bodies, Lennard-Jones planes, inlet and outlet zones, flow-rate sections.

They are recorded (and bodies get their mass properties) so that a scene can be written
today; ``Scene.write_case`` refuses a scene that uses any of them, naming it, because the
v1 solver would have to ignore them (docs/formats.md, "Groups reserved for later
versions").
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
    normal: np.ndarray


@dataclass
class Zone:
    name: str
    kind: str  # "inlet" or "outlet"
    geometry: Geometry
    velocity: np.ndarray | None = None


@dataclass
class Section:
    name: str
    origin: np.ndarray
    normal: np.ndarray
    size: tuple


def unsupported_message(kind: str, name: str) -> str:
    return (
        f"{kind} {name!r} is not supported by the v1 solver yet (case schema version 1 "
        "has no place for it); remove it from the scene to write a case"
    )
