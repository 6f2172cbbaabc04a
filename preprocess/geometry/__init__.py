"""Geometry objects of a scene."""

from .base import Geometry, rotation_matrix
from .dem import DEM
from .mesh import Mesh
from .pointcloud import PointCloud
from .polygon import Polygon, Prism
from .primitives import Box, Cylinder, Plane, Sphere

__all__ = [
    "DEM",
    "Box",
    "Cylinder",
    "Geometry",
    "Mesh",
    "Plane",
    "PointCloud",
    "Polygon",
    "Prism",
    "Sphere",
    "rotation_matrix",
]
