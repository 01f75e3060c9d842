#!/usr/bin/python3
"""Surfaces written and read by nibabel, the independent reader and writer of the surface tests.

  nibabel_surfaces.py dump FILE OUT.json   what nibabel reads from a GIfTI or FreeSurfer surface
  nibabel_surfaces.py write DIR            the test sphere in every form the tests read

The sphere: an icosphere (642 vertices, 1280 triangles, outward; the clip pictures use a finer one,
10242 vertices) of radius 30 mm about the tkregister RAS origin; its volume-info footer's c_ras (5, -10, 8) puts its centre there in
scanner RAS.
"""

import base64
import json
import sys
from collections import OrderedDict

import numpy as np
import nibabel as nib
from nibabel.freesurfer import io as fsio

CRAS = np.array([5.0, -10.0, 8.0])
RADIUS = 30.0


def icosphere(subdivisions=3):
    t = (1 + 5**0.5) / 2
    vertices = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
                (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    vertices = [np.array(v, float) / np.linalg.norm(v) for v in vertices]
    for _ in range(subdivisions):
        middles = {}
        finer = []

        def middle(a, b):
            key = (min(a, b), max(a, b))
            if key not in middles:
                m = vertices[a] + vertices[b]
                vertices.append(m / np.linalg.norm(m))
                middles[key] = len(vertices) - 1
            return middles[key]

        for a, b, c in faces:
            ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
            finer += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = finer
    return np.array(vertices) * RADIUS, np.array(faces, np.int32)


def volume_info():
    return OrderedDict(
        head=np.array([2, 0, 20], np.int32), valid='1  # volume info valid', filename='T1.mgz',
        volume=np.array([256, 256, 256]), voxelsize=np.array([1.0, 1.0, 1.0]),
        xras=np.array([-1.0, 0.0, 0.0]), yras=np.array([0.0, 0.0, -1.0]),
        zras=np.array([0.0, 1.0, 0.0]), cras=CRAS)


def gifti(vertices, faces, encoding, xform=None):
    pointset = nib.gifti.GiftiDataArray(
        vertices.astype(np.float32), intent='NIFTI_INTENT_POINTSET',
        datatype='NIFTI_TYPE_FLOAT32', encoding=encoding)
    if xform is not None:
        pointset.coordsys = nib.gifti.GiftiCoordSystem(
            dataspace='NIFTI_XFORM_UNKNOWN', xformspace='NIFTI_XFORM_SCANNER_ANAT', xform=xform)
    triangles = nib.gifti.GiftiDataArray(
        faces.astype(np.int32), intent='NIFTI_INTENT_TRIANGLE', datatype='NIFTI_TYPE_INT32',
        encoding=encoding)
    return nib.gifti.GiftiImage(darrays=[pointset, triangles])


def big_endian(path):
    """nibabel writes the machine's byte order: swap its Base64Binary arrays to big-endian."""
    text = open(path).read()
    parts = text.split('<Data>')
    for i in range(1, len(parts)):
        data, rest = parts[i].split('</Data>', 1)
        raw = np.frombuffer(base64.b64decode(data), '<u4')
        parts[i] = base64.b64encode(raw.astype('>u4').tobytes()).decode() + '</Data>' + rest
    text = '<Data>'.join(parts).replace('Endian="LittleEndian"', 'Endian="BigEndian"')
    assert 'Encoding="Base64Binary"' in text
    open(path, 'w').write(text)


def write(folder):
    vertices, faces = icosphere()
    fsio.write_geometry(f'{folder}/lh.sphere', vertices, faces, volume_info=volume_info())
    fsio.write_geometry(f'{folder}/nofooter.sphere', vertices, faces)
    scanner = vertices + CRAS
    nib.save(gifti(scanner, faces, 'GIFTI_ENCODING_B64GZ'), f'{folder}/sphere.b64gz.surf.gii')
    nib.save(gifti(scanner, faces, 'GIFTI_ENCODING_ASCII'), f'{folder}/sphere.ascii.surf.gii')
    nib.save(gifti(scanner, faces, 'GIFTI_ENCODING_B64BIN'), f'{folder}/sphere.b64big.surf.gii')
    big_endian(f'{folder}/sphere.b64big.surf.gii')
    # tkregister RAS with the c_ras as the coordinate system's transform.
    xform = np.eye(4)
    xform[:3, 3] = CRAS
    nib.save(gifti(vertices, faces, 'GIFTI_ENCODING_B64GZ', xform=xform),
             f'{folder}/sphere.xform.surf.gii')
    # The clip pictures: a finer sphere (10242 vertices, as FreeSurfer's ic5), whose facets lie
    # within 0.01 mm of the true sphere, so that it clips what --clip-shape sphere clips.
    fine, fine_faces = icosphere(5)
    fsio.write_geometry(f'{folder}/lh.fine.sphere', fine, fine_faces, volume_info=volume_info())
    nib.save(gifti(fine + CRAS, fine_faces, 'GIFTI_ENCODING_B64GZ'),
             f'{folder}/sphere.fine.b64gz.surf.gii')
    # An open patch: the sphere's triangles above z = 10.
    keep = faces[(vertices[faces][:, :, 2] > 10).all(axis=1)]
    nib.save(gifti(scanner, keep, 'GIFTI_ENCODING_B64GZ'), f'{folder}/patch.surf.gii')


def dump(path, out):
    if path.endswith('.gii'):
        image = nib.load(path)
        points = image.get_arrays_from_intent('NIFTI_INTENT_POINTSET')[0]
        triangles = image.get_arrays_from_intent('NIFTI_INTENT_TRIANGLE')[0]
        vertices = points.data.astype(np.float64)
        # nibabel leaves a MatrixData written on one line (external.gii's) as 16 values.
        xform = None if points.coordsys is None else \
            np.asarray(points.coordsys.xform, float).reshape(4, 4)
        if xform is not None and not np.allclose(xform, np.eye(4)) and np.any(xform):
            vertices = nib.affines.apply_affine(xform, vertices)
        faces = triangles.data
    else:
        vertices, faces, info = fsio.read_geometry(path, read_metadata=True)
        if 'cras' in info:
            vertices = vertices + info['cras']
    with open(out, 'w') as file:
        json.dump({'vertices': np.asarray(vertices, float).reshape(-1, 3).tolist(),
                   'faces': np.asarray(faces, int).reshape(-1, 3).tolist()}, file)


if __name__ == '__main__':
    if sys.argv[1] == 'dump':
        dump(sys.argv[2], sys.argv[3])
    elif sys.argv[1] == 'write':
        write(sys.argv[2])
    else:
        sys.exit(f'unknown command {sys.argv[1]}')
