"""hydrosph.preprocess: scene geometry -> particles -> case.h5.

See preprocess/README.md for the API; docs/formats.md for what case.h5 holds.
"""

from hydrosph import __version__

from .case_file import read_case_file, validate_case, write_case_file
from .errors import PreprocessError
from .geometry import DEM, Box, Cylinder, Geometry, Mesh, Plane, PointCloud, Polygon, Prism, Sphere
from .inside import check_watertight, inside_mesh
from .scene import Particles, Scene
from .summary import Summary

__all__ = [
    "DEM",
    "Box",
    "Cylinder",
    "Geometry",
    "Mesh",
    "Particles",
    "Plane",
    "PointCloud",
    "Polygon",
    "PreprocessError",
    "Prism",
    "Scene",
    "Sphere",
    "Summary",
    "__version__",
    "check_watertight",
    "inside_mesh",
    "read_case_file",
    "validate_case",
    "write_case_file",
]
