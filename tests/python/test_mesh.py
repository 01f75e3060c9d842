"""`volclip.mesh`: closed, outward surfaces in world mm whose volume is the labels' volume.

The volume of a closed triangle mesh is the sum of the signed volumes of the tetrahedra from
the origin to each triangle, computed here in numpy; it must be within 5 % of the voxel count
times the voxel volume (|det| of the affine's 3x3), counted in numpy from nibabel's data.
"""

import numpy as np
import pytest

from conftest import HIPPOCAMPI


def signed_volume(vertices, faces):
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def edge_uses(faces):
    """How many faces use each undirected edge."""
    f = np.asarray(faces, dtype=np.int64)
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    edges.sort(axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return counts


def check_mesh(vertices, faces):
    vertices = np.asarray(vertices)
    faces = np.asarray(faces)
    assert vertices.ndim == 2 and vertices.shape[1] == 3 and len(vertices) > 0
    assert faces.ndim == 2 and faces.shape[1] == 3 and len(faces) > 0
    assert faces.dtype == np.int32, f"faces are {faces.dtype}, the contract says int32"
    assert np.issubdtype(vertices.dtype, np.floating)
    assert faces.min() >= 0 and faces.max() < len(vertices)
    assert np.isfinite(vertices).all()
    return vertices, faces


@pytest.fixture(scope="module")
def aal_image(nib, aal):
    return nib.load(str(aal))


@pytest.fixture(scope="module")
def aal_data(aal_image):
    return np.asarray(aal_image.dataobj).astype(np.int32)


@pytest.mark.parametrize("ids", [HIPPOCAMPI, [71, 72], [1]], ids=["hippocampi", "caudate", "precentral-L"])
def test_mesh_volume_is_the_voxel_volume(ids, volclip, aal_labels, aal_data, aal_image):
    vertices, faces = check_mesh(*volclip.mesh(aal_labels, ids))
    voxels = np.count_nonzero(np.isin(aal_data, ids))
    expected = voxels * abs(np.linalg.det(aal_image.affine[:3, :3]))
    volume = signed_volume(vertices, faces)
    assert volume > 0, "the surface is not outward (negative signed volume)"
    assert abs(volume - expected) <= 0.05 * expected, f"mesh {volume:.0f} mm3, voxels {expected:.0f} mm3"
    # Closed and 2-manifold: each edge between exactly two triangles.
    uses = edge_uses(faces)
    assert (uses == 2).all(), f"{np.count_nonzero(uses != 2)} edges not shared by exactly two triangles"


def test_mesh_is_in_world_mm(volclip, aal_labels, aal_data, aal_image):
    vertices, _ = check_mesh(*volclip.mesh(aal_labels, HIPPOCAMPI))
    idx = np.argwhere(np.isin(aal_data, HIPPOCAMPI))
    corners = np.array([[i, j, k, 1.0] for i in (idx[:, 0].min(), idx[:, 0].max())
                        for j in (idx[:, 1].min(), idx[:, 1].max())
                        for k in (idx[:, 2].min(), idx[:, 2].max())])
    world = (aal_image.affine @ corners.T).T[:, :3]
    lo, hi = world.min(axis=0), world.max(axis=0)
    # The surface lies on the voxels' outer faces or within them (smoothing pulls it in).
    assert (vertices.min(axis=0) >= lo - 1.0).all() and (vertices.max(axis=0) <= hi + 1.0).all()
    assert (vertices.min(axis=0) <= lo + 1.5).all() and (vertices.max(axis=0) >= hi - 1.5).all()


def test_mesh_of_a_flipped_grid_is_outward_and_right(volclip, harvard_oxford, nib):
    """HarvardOxford's affine flips x (a left-handed grid): still outward, still its volume."""
    image = nib.load(str(harvard_oxford))
    data = np.asarray(image.dataobj).astype(np.int32)
    labels = volclip.load_labels(str(harvard_oxford))
    label = int(np.bincount(data.ravel())[1:].argmax()) + 1  # the largest label
    vertices, faces = check_mesh(*volclip.mesh(labels, [label]))
    expected = np.count_nonzero(data == label) * abs(np.linalg.det(image.affine[:3, :3]))
    volume = signed_volume(vertices, faces)
    assert volume > 0, "the surface of a flipped grid is inside out"
    assert abs(volume - expected) <= 0.05 * expected
    # World x of the label's voxels, through the flipped affine.
    idx = np.argwhere(data == label)
    x = image.affine[0, 0] * idx[:, 0] + image.affine[0, 3]
    assert abs(vertices[:, 0].mean() - x.mean()) < 5.0


def test_mesh_from_a_label_map_array(volclip):
    """A sphere of radius 12 voxels on an anisotropic grid (0.8 x 1 x 1.5 mm)."""
    n = 48
    i, j, k = np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij")
    affine = np.diag([0.8, 1.0, 1.5, 1.0])
    affine[:3, 3] = (10, -20, 30)
    centre_mm = np.array([n / 2 * 0.8, n / 2 * 1.0, n / 2 * 1.5])
    mm = np.stack([i * 0.8, j * 1.0, k * 1.5], axis=-1)
    radius = 14.0
    mask = (np.linalg.norm(mm - centre_mm, axis=-1) <= radius).astype(np.uint8) * 5
    labels = volclip.LabelMap.from_array(mask, affine)
    assert list(labels.ids) == [5]
    vertices, faces = check_mesh(*volclip.mesh(labels, [5]))
    expected = np.count_nonzero(mask) * 0.8 * 1.0 * 1.5
    volume = signed_volume(vertices, faces)
    assert abs(volume - expected) <= 0.05 * expected, f"mesh {volume:.0f} mm3, voxels {expected:.0f} mm3"
    np.testing.assert_allclose(vertices.mean(axis=0), centre_mm + affine[:3, 3], atol=0.5)


def test_decimate_and_smooth(volclip, aal_labels):
    _, full = volclip.mesh(aal_labels, HIPPOCAMPI)
    _, half = check_mesh(*volclip.mesh(aal_labels, HIPPOCAMPI, decimate=0.5))
    assert 0.4 * len(full) <= len(half) <= 0.6 * len(full)
    raw_vertices, raw_faces = check_mesh(*volclip.mesh(aal_labels, HIPPOCAMPI, smooth=0))
    smooth_vertices, _ = volclip.mesh(aal_labels, HIPPOCAMPI)
    assert not np.allclose(np.sort(raw_vertices, axis=0), np.sort(np.asarray(smooth_vertices), axis=0))
