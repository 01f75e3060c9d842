"""Geometry round trips through nibabel, and label maps on other grids land on the same voxels.

The affine of `Volume.from_array` / `from_nibabel` is nibabel's `img.affine`: voxel (i, j, k) to
world RAS mm. HarvardOxford's is x flipped (-1 on the diagonal), Colin27's is not.
"""

import numpy as np
import pytest

from conftest import HIPPOCAMPI, assert_rgb_close


def shift(i, j, k):
    m = np.eye(4)
    m[:3, 3] = (i, j, k)
    return m


@pytest.mark.parametrize("which", ["ch2", "harvard_oxford"])
def test_from_nibabel_has_the_geometry_of_load_volume(which, request, volclip, nib):
    path = request.getfixturevalue(which)
    image = nib.load(str(path))
    from_file = volclip.load_volume(str(path))
    from_nib = volclip.Volume.from_nibabel(image)

    assert tuple(from_nib.dims) == tuple(image.shape[:3])
    assert tuple(from_file.dims) == tuple(image.shape[:3])
    np.testing.assert_allclose(np.asarray(from_nib.world_from_voxel), np.asarray(from_file.world_from_voxel),
                               atol=1e-5)
    np.testing.assert_allclose(np.asarray(from_nib.world_from_voxel), image.affine, atol=1e-5)
    assert np.asarray(from_nib.world_from_voxel).shape == (4, 4)
    np.testing.assert_allclose(np.asarray(from_nib.spacing, dtype=float), image.header.get_zooms()[:3],
                               rtol=1e-6)
    np.testing.assert_allclose(np.asarray(from_file.spacing, dtype=float), image.header.get_zooms()[:3],
                               rtol=1e-6)
    # Values in scanner units: nibabel's scaled data.
    expected = np.asarray(image.get_fdata(dtype=np.float64))
    np.testing.assert_allclose(np.asarray(from_nib.array(), dtype=np.float64), expected)
    np.testing.assert_allclose(np.asarray(from_file.array(), dtype=np.float64), expected)


def test_the_flipped_affine_is_not_the_identity_of_the_other(volclip, harvard_oxford, ch2):
    """Guards the test above: the two files' affines differ in the sign of x, so agreeing with
    nibabel on both means the flip is carried, not dropped."""
    flipped = np.asarray(volclip.load_volume(str(harvard_oxford)).world_from_voxel)
    plain = np.asarray(volclip.load_volume(str(ch2)).world_from_voxel)
    assert flipped[0, 0] < 0 < plain[0, 0]


def test_from_nibabel_renders_as_load_volume(volclip, nib, harvard_oxford):
    image = nib.load(str(harvard_oxford))
    a = volclip.Scene(volclip.Volume.from_nibabel(image)).render(size=(96, 96), azimuth=70, elevation=15)
    b = volclip.Scene(volclip.load_volume(str(harvard_oxford))).render(size=(96, 96), azimuth=70, elevation=15)
    assert_rgb_close(a, b, 60.0, what="from_nibabel against load_volume")


# ---------------------------------------------------------------- label maps on other grids


@pytest.fixture(scope="module")
def aal_image(nib, aal):
    return nib.load(str(aal))


@pytest.fixture(scope="module")
def aal_data(aal_image):
    return np.asarray(aal_image.dataobj).astype(np.int32)


# A block of AAL holding both hippocampi whole (their voxels span about i 51..132, j 84..125,
# k 44..83), with its own affine: the origin moved to the block's first voxel.
LO = (40, 70, 30)
HI = (145, 140, 100)


def block_of(aal_data, aal_image, flip_x=False, fortran=False):
    block = aal_data[LO[0]:HI[0], LO[1]:HI[1], LO[2]:HI[2]]
    affine = aal_image.affine @ shift(*LO)
    if flip_x:
        # Voxel i of the flipped block is voxel (n - 1 - i) of the block.
        n = block.shape[0]
        flip = np.eye(4)
        flip[0, 0] = -1
        flip[0, 3] = n - 1
        block = block[::-1]
        affine = affine @ flip
    block = np.asfortranarray(block) if fortran else np.ascontiguousarray(block)
    return block, affine


def test_the_block_holds_the_hippocampi_whole(aal_data):
    inside = np.isin(aal_data, HIPPOCAMPI)
    block = np.zeros_like(inside)
    block[LO[0]:HI[0], LO[1]:HI[1], LO[2]:HI[2]] = True
    assert inside.sum() > 1000 and not (inside & ~block).any()


def dice(a, b):
    a = np.asarray(a, bool)
    b = np.asarray(b, bool)
    return 2.0 * np.count_nonzero(a & b) / max(1, np.count_nonzero(a) + np.count_nonzero(b))


@pytest.mark.parametrize("variant", ["shifted", "shifted-flipped-fortran"])
def test_a_label_map_on_another_grid_lands_on_the_same_voxels(variant, volclip, ch2_volume, aal_data,
                                                              aal_image):
    block, affine = block_of(aal_data, aal_image, flip_x="flipped" in variant, fortran="fortran" in variant)
    labels = volclip.LabelMap.from_array(block, affine)
    assert set(HIPPOCAMPI) <= set(labels.ids)

    field = volclip.voxelize(labels, HIPPOCAMPI, like=ch2_volume, kind="binary")
    np.testing.assert_allclose(np.asarray(field.world_from_voxel), np.asarray(ch2_volume.world_from_voxel),
                               atol=1e-5)
    inside = np.asarray(field.array()) > 127
    assert inside.shape == tuple(ch2_volume.dims)
    # The same voxels as the atlas on its own grid (the ch2 grid is AAL's): a block whose affine
    # were ignored would land 40, 70 and 30 voxels away, and share none of them.
    truth = np.isin(aal_data, HIPPOCAMPI)
    assert dice(inside, truth) > 0.98, f"Dice {dice(inside, truth):.4f} with the atlas' own voxels"


def test_a_label_map_on_another_grid_meshes_in_the_same_place(volclip, aal_data, aal_image, aal_labels):
    block, affine = block_of(aal_data, aal_image, flip_x=True)
    v_block, f_block = volclip.mesh(volclip.LabelMap.from_array(block, affine), HIPPOCAMPI)
    v_full, f_full = volclip.mesh(aal_labels, HIPPOCAMPI)
    v_block = np.asarray(v_block)
    v_full = np.asarray(v_full)
    # The smoothed surface moves a little with the triangulation of the mirrored grid (its
    # extent by up to 0.05 mm, measured); a block placed one voxel off would move it by 1 mm.
    np.testing.assert_allclose(v_block.min(axis=0), v_full.min(axis=0), atol=0.25)
    np.testing.assert_allclose(v_block.max(axis=0), v_full.max(axis=0), atol=0.25)
    np.testing.assert_allclose(v_block.mean(axis=0), v_full.mean(axis=0), atol=0.25)


def test_a_label_map_on_another_grid_renders_as_the_atlas(volclip, ch2_volume, aal_data, aal_image, aal_labels):
    block, affine = block_of(aal_data, aal_image)
    camera = dict(azimuth=60, elevation=20)
    clip = volclip.Clip.labels(HIPPOCAMPI, mode="probe")
    moved = volclip.Scene(ch2_volume, labels=volclip.LabelMap.from_array(block, affine), clips=[clip])
    atlas = volclip.Scene(ch2_volume, labels=aal_labels, clips=[volclip.Clip.labels(HIPPOCAMPI, mode="probe")])
    assert_rgb_close(moved.render(size=(128, 128), **camera), atlas.render(size=(128, 128), **camera), 50.0,
                     what="the hippocampi of a block of AAL against those of the atlas")


def test_label_map_from_array_keeps_ids_and_names(volclip, aal_data, aal_image):
    block, affine = block_of(aal_data, aal_image)
    names = {37: "left hippocampus", 38: "right hippocampus"}
    labels = volclip.LabelMap.from_array(block, affine, names=names, colours={37: (1.0, 0.0, 0.0)})
    assert sorted(labels.ids) == sorted(int(i) for i in np.unique(block) if i != 0)
    assert labels.names[37] == "left hippocampus" and labels.names[38] == "right hippocampus"


def test_load_labels_reads_the_table(volclip, aal_labels, aal):
    table = {}
    for line in (aal.parent / "aal.nii.txt").read_text().splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].isdigit():
            table[int(parts[0])] = parts[1]
    assert len(aal_labels.ids) == len(table)
    assert aal_labels.names[37] == table[37] == "Hippocampus_L"
    assert aal_labels.names[38] == table[38]
