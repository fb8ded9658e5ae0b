"""Objects: boxes and polycubes of unit cells, curved meshes cut into surface patches, mesh
files read, checked and scaled, and their convex parts for collision.

An object knows its locations (the labels the metrics use), their neighbours and geodesic
distances, and its symmetries; it knows nothing of hands or physics (docs/model.md section 1).
"""

from haptics.objects.box import FACES, BadObject, Box, Location
from haptics.objects.convex import ConvexParts, convex_parts
from haptics.objects.landmarks import check_landmarks, draw_landmarks, object_surface
from haptics.objects.mesh import BadMesh, load_object
from haptics.objects.parse import NAMED_OBJECTS, parse_object
from haptics.objects.patches import PatchedMesh
from haptics.objects.polycube import Polycube

Shape = Box | PatchedMesh
"""Any object: a box or polycube (``Polycube`` is a ``Box``), or a curved mesh."""

__all__ = [
    "FACES",
    "NAMED_OBJECTS",
    "BadMesh",
    "BadObject",
    "Box",
    "ConvexParts",
    "Location",
    "PatchedMesh",
    "Polycube",
    "Shape",
    "check_landmarks",
    "convex_parts",
    "draw_landmarks",
    "load_object",
    "object_surface",
    "parse_object",
]
