"""The picture of an object as the hand will know it: a PNG of the expected size, in colour, fast."""

import time  # the budget is CPU time: the machine may be shared

import matplotlib.image
import numpy as np
import pytest
import trimesh

from haptics.objects.box import Box
from haptics.objects.patches import PatchedMesh
from haptics.objects.polycube import Polycube
from studies.mesh_picture import PIXELS, draw_object


def _picture(path):
    image = matplotlib.image.imread(path)
    assert image.shape[:2] == (PIXELS[1], PIXELS[0])
    return image


def _colours(image) -> int:
    """Distinct colours, quantised (anti-aliasing makes many near-duplicates)."""
    rgb = np.round(image[..., :3] * 15).reshape(-1, 3)
    return len(np.unique(rgb, axis=0))


@pytest.fixture(scope="module")
def sphere():
    return PatchedMesh(trimesh.creation.icosphere(subdivisions=3, radius=1.5), name="sphere")


@pytest.fixture(scope="module")
def ring():
    """A concave mesh: a thick ring (its hole makes it concave)."""
    return PatchedMesh(trimesh.creation.annulus(r_min=0.8, r_max=2.0, height=1.2, sections=32), name="ring")


def test_a_sphere_with_landmarks(sphere, tmp_path):
    out = tmp_path / "sphere.png"
    start = time.process_time()
    written = draw_object(sphere, out, landmarks=[1, 5, 9])
    assert time.process_time() - start < 5.0
    assert written == out and out.is_file()
    image = _picture(out)
    assert _colours(image) > 40  # patches of many colours, black landmarks, the start and goal
    # Black landmark patches are there (near-black pixels beyond the text's).
    assert (image[..., :3].max(axis=2) < 0.12).sum() > 200


def test_a_concave_mesh_with_parts_and_repairs(ring, tmp_path):
    parts = ring.collision_parts()  # CoACD: worked out before the timing
    assert len(parts.parts) > 1
    original = ring.raw.copy()
    original.update_faces(np.arange(len(original.faces)) >= 4)  # the file's mesh had a hole
    repairs = [{"name": "fill holes", "detail": "1 hole closed", "deviation": 0.02, "volume_change": 0.001}]
    out = tmp_path / "ring.png"
    start = time.process_time()
    draw_object(ring, out, landmarks=[0, 3], parts=parts, original=original, repairs=repairs)
    assert time.process_time() - start < 5.0
    image = _picture(out)
    assert _colours(image) > 40
    # The open edges of the file's mesh are drawn in pure red.
    red = (image[..., 0] > 0.9) & (image[..., 1] < 0.15) & (image[..., 2] < 0.15)
    assert red.sum() > 20


def test_a_large_mesh_is_drawn_simplified_and_fast(tmp_path):
    mesh = trimesh.creation.icosphere(subdivisions=5, radius=3.0)  # 20 480 faces, more once cut
    obj = PatchedMesh(mesh, name="big")
    assert len(obj.mesh.faces) > 10_000
    start = time.process_time()
    draw_object(obj, tmp_path / "big.png", original=obj.raw)
    assert time.process_time() - start < 5.0
    assert _colours(_picture(tmp_path / "big.png")) > 20


@pytest.mark.parametrize(
    "obj", [Box((3, 2, 1)), Polycube({(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 0, 1), (0, 1, 0)}, name="L")]
)
def test_boxes_and_polycubes_as_unit_squares(obj, tmp_path):
    out = draw_object(obj, tmp_path / "box.png", landmarks=[0, 2])
    assert _colours(_picture(out)) > 20


def test_landmarks_must_be_locations(sphere, tmp_path):
    with pytest.raises(ValueError, match="not location ids"):
        draw_object(sphere, tmp_path / "x.png", landmarks=[sphere.n_locations])
