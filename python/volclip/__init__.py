"""volclip: clip MR volumes with geometry from segmentations, and render them, from Python.

The module over volclip's scene library: load volumes and label maps (or give numpy arrays),
clip them with labels, meshes, shapes and planes (depth-peel, voxel techniques; probe or cut),
tag and fade labels, and render headless on the GPU into numpy arrays. A render from Python is
the picture ``volclip render`` writes for the same scene.

Example::

    import volclip
    T = "/usr/share/mricron/templates"
    vol = volclip.load_volume(f"{T}/ch2.nii.gz")
    labels = volclip.load_labels(f"{T}/aal.nii.gz")
    hippocampi = volclip.Clip.labels(["Hippocampus_L", "Hippocampus_R"], mode="probe")
    with volclip.Scene(vol, labels, clips=[hippocampi]) as scene:
        rgba = scene.render(size=(512, 512), azimuth=60, elevation=20)  # uint8 (H, W, 4)

    import nibabel, numpy
    img = nibabel.load(f"{T}/ch2.nii.gz")
    vol = volclip.Volume.from_nibabel(img)        # or Volume.from_array(array, img.affine)
    vertices, faces = volclip.mesh(labels, [37, 38])  # world mm

Contents:

- data: load_volume, load_labels, Volume (from_array, from_nibabel), LabelMap (from_array)
- scenes: Clip, Tags, Fade, Overlay, Scene (render, render_turntable, render_movie, frames,
  from_preset, save_preset)
- movies: Movie (what render_movie returns), show_movie (a movie inline in a notebook)
- segmentation: mesh, voxelize; files: info
- limits: set_max_memory, get_max_memory (the largest decoded image a file may ask for, 1 GiB by
  default); allow_outside_data=True of load_volume, load_labels and info
- errors: Error (a ValueError) for bad input, with the command line's one-line message;
  FileNotFoundError for a missing file; TypeError for an argument of the wrong type.

Renders run on one headless EGL context that the module makes on first use; renders from
several threads take turns on it. Loading, building and rendering release the GIL.
"""

import warnings as _warnings

from ._volclip import (  # noqa: F401
    Clip,
    Error,
    Fade,
    LabelMap,
    Overlay,
    Scene,
    Tags,
    Volume,
    get_max_memory,
    info,
    load_labels,
    load_volume,
    mesh,
    set_max_memory,
    voxelize,
)
from ._volclip import __version__  # noqa: F401  (the project's, as `volclip --version` prints)

__all__ = [
    "Clip",
    "Error",
    "Fade",
    "LabelMap",
    "Movie",
    "Overlay",
    "Scene",
    "Tags",
    "Volume",
    "get_max_memory",
    "info",
    "load_labels",
    "load_volume",
    "mesh",
    "set_max_memory",
    "show_movie",
    "voxelize",
]


class Movie:
    """A movie that Scene.render_movie wrote: its path, frame count and rate.

    In a notebook it shows itself inline (_repr_html_, as show_movie does).
    """

    def __init__(self, path, frames, fps):
        self.path = str(path)
        self.frames = frames
        self.fps = fps

    def __repr__(self):
        return f"volclip.Movie({self.path!r}, frames={self.frames}, fps={self.fps})"

    def _repr_html_(self):
        return show_movie(self.path)._repr_html_()


class _MovieView:
    """What show_movie returns: HTML that a notebook shows."""

    def __init__(self, html):
        self._html = html

    def _repr_html_(self):
        return self._html


def show_movie(path, width=None):
    """Show a movie inline in a notebook (Jupyter displays what this returns).

    An MP4 (H.264) plays in a <video> element, its bytes embedded, so the notebook keeps it
    without the file. A folder of PNG frames shows its first frame. Browsers do not play MJPEG
    AVI: it is named, with the advice to write an MP4. width: of the picture in pixels (default:
    the movie's own).
    """
    import base64
    import html
    import os

    path = os.fspath(path)
    size = f' width="{int(width)}"' if width else ""
    if os.path.isdir(path):
        first = os.path.join(path, "frame-00000.png")
        if not os.path.exists(first):
            raise FileNotFoundError(2, "no such file or directory", first)
        with open(first, "rb") as f:
            data = base64.b64encode(f.read()).decode("ascii")
        return _MovieView(f'<img{size} src="data:image/png;base64,{data}" '
                          f'alt="{html.escape(path)}: first frame">')
    if not os.path.exists(path):
        raise FileNotFoundError(2, "no such file or directory", path)
    if path.lower().endswith(".mp4"):
        with open(path, "rb") as f:
            data = base64.b64encode(f.read()).decode("ascii")
        return _MovieView(f'<video{size} controls loop autoplay muted '
                          f'src="data:video/mp4;base64,{data}"></video>')
    return _MovieView(f"<p>{html.escape(path)}: browsers do not play this container; "
                      "write the movie as FILE.mp4 to see it here.</p>")


def _image_parts(img, frame, frame_required=False):
    """The 3D voxel array and affine of a nibabel spatial image (one frame of a 4D one).

    Anything with .affine and .dataobj (nibabel's images) or .get_fdata() is taken. frame: of
    a 4D image, default 0 with a warning, or an Error with frame_required (an overlay's frame,
    as `--overlay` asks for one).
    """
    import numpy as np

    if not hasattr(img, "affine") or not (hasattr(img, "dataobj") or hasattr(img, "get_fdata")):
        raise TypeError("expected a nibabel spatial image (with .dataobj or .get_fdata() and "
                        ".affine), got " + type(img).__name__)
    affine = img.affine
    if affine is None:
        raise Error("the nibabel image has no affine")
    # dataobj reads one frame of a 4D image without the others; get_fdata() reads them all.
    dataobj = img.dataobj if hasattr(img, "dataobj") else np.asanyarray(img.get_fdata())
    shape = tuple(img.shape) if hasattr(img, "shape") else tuple(dataobj.shape)
    if len(shape) > 3 and all(n == 1 for n in shape[4:]):
        if frame is None:
            if frame_required and shape[3] > 1:
                raise Error(f"frame: the image has {shape[3]} frames (4D): give frame=N "
                            "(from 0)")
            if shape[3] > 1:
                _warnings.warn(f"the image has {shape[3]} frames (4D); showing frame 0 "
                               "(frame=N picks another)", stacklevel=3)
            frame = 0
        if not 0 <= frame < shape[3]:
            raise Error(f"frame {frame}: the image has {shape[3]} frames")
        data = np.asanyarray(dataobj[..., frame])
        data = data.reshape(shape[:3])
    else:
        if frame not in (None, 0):
            raise Error(f"frame {frame}: the image is not 4D")
        data = np.asanyarray(dataobj)
    return data, np.asarray(affine, dtype=np.float64)


def _volume_from_nibabel(img, frame=None):
    """A Volume from any nibabel spatial image (Nifti1Image, Nifti2Image, MGHImage, ...).

    The voxels are img.dataobj as numpy gives them (the file's scaling applied), the geometry
    img.affine (voxel -> RAS mm, what volclip uses), so load_volume(path) and
    Volume.from_nibabel(nibabel.load(path)) have the same world_from_voxel. frame: of a 4D image
    (default 0, with a warning). The voxels are converted once, as by Volume.from_array.
    """
    data, affine = _image_parts(img, frame)
    return Volume.from_array(data, affine)


def _labels_from_nibabel(img, names=None, colours=None):
    """A LabelMap from a nibabel image of integer label ids (see LabelMap.from_array).

    Float data whose values are all whole numbers (nibabel's scaled integers) is accepted and
    converted to uint16; other floats raise Error.
    """
    import numpy as np

    data, affine = _image_parts(img, None)
    if data.dtype.kind == "f":
        if not np.all(np.isfinite(data)) or not np.all(data == np.round(data)):
            raise Error("label image: the values are not all whole numbers")
        if data.size and (data.min() < 0 or data.max() > 65535):
            raise Error("label image: label ids must be 0..65535")
        data = data.astype(np.uint16)
    return LabelMap.from_array(data, affine, names=names, colours=colours)


for _name in __all__:
    try:
        globals()[_name].__module__ = "volclip"
    except (AttributeError, TypeError):
        pass

Volume.from_nibabel = staticmethod(_volume_from_nibabel)
LabelMap.from_nibabel = staticmethod(_labels_from_nibabel)
