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
  FileNotFoundError for a missing file; TypeError, in one line naming the argument, for an
  argument of the wrong type.
- nibabel and numpy: Volume and LabelMap have .affine, .shape, .dtype, np.asarray(them) and
  .to_nibabel(); Scene takes nibabel images and paths for its volume and labels.

Keywords spelt colour, colours and centre may be spelt color, colors and center. Ctrl-C stops a
long render (drawn in bands), mesh or voxelize within a fraction of a second.

Renders run on one headless EGL context that the module makes on first use; renders from
several threads take turns on it. Loading, building and rendering release the GIL.
"""

import os as _os

from . import _volclip as _native
from ._calls import (
    BOOL as _BOOL,
    CALLABLE as _CALLABLE,
    INT as _INT,
    NONE as _NONE,
    NUMBER as _NUMBER,
    PATH as _PATH,
    STR as _STR,
    check_property as _check_property,
    entry_point as _entry_point,
    image_kind as _image_kind,
    instance_of as _instance_of,
    is_image as _is_image,
    native_doc as _native_doc,
    warn as _warn,
)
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
                _warn(f"the image has {shape[3]} frames (4D); showing frame 0 "
                      "(frame=N picks another)")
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


# ---------------------------------------------------------------------------------------------
# The entry points: Python functions with real signatures in front of the extension's (see
# _calls.py), which check the types the C++ side converts itself and take the American spellings.

_OPTIONAL_INT = _INT | _NONE
_OPTIONAL_NUMBER = _NUMBER | _NONE
_OPTIONAL_STR = _STR | _NONE
_PROGRESS = _CALLABLE | _NONE
_VOLUME = _instance_of(Volume, "a volclip.Volume") | _image_kind("a nibabel image") | _PATH
_LABELS = (_instance_of(LabelMap, "a volclip.LabelMap") | _image_kind("a nibabel image") |
           _PATH | _NONE)
_TECHNIQUE = {"technique": _STR, "mode": _STR}


@_entry_point("load_volume", {"path": _PATH, "frame": _OPTIONAL_INT, "series": _OPTIONAL_STR,
                              "allow_outside_data": _BOOL}, doc=_native_doc(_native.load_volume))
def load_volume(path, frame=None, series=None, allow_outside_data=False):
    return _native.load_volume(path, frame, series, allow_outside_data)


def _not_a_label_map(labels, path):
    """Why a label map read from `path` looks like an image of intensities (a T1), or None.

    A label map is made of regions: its value stays the same between most neighbouring voxels
    inside it. An MR image's values change between most of them (noise, gradients), whatever
    its number of distinct values.
    """
    import numpy as np

    ids = labels.ids
    if len(ids) < 32:
        return None
    a = labels.array()
    # Neighbours along x and y in up to 16 slices across z: enough to tell, and little memory.
    slices = a[:, :, np.unique(np.linspace(0, a.shape[2] - 1, 16).astype(int))]
    changes = inside = 0
    for lo, hi in [(slices[:-1], slices[1:]), (slices[:, :-1], slices[:, 1:])]:
        both = (lo != 0) & (hi != 0)
        inside += int(np.count_nonzero(both))
        changes += int(np.count_nonzero((lo != hi) & both))
    changing = changes / inside if inside else 0.0
    if changing < 0.5 and len(ids) <= 5000:
        return None
    reasons = [f"{len(ids)} distinct values"]
    if changing >= 0.5:
        reasons.append(f"which differ between {changing:.0%} of its neighbouring voxels, as an "
                       "image's intensities do (a label map's regions keep one value)")
    try:
        stored = info(path).get("type", "")
    except (Error, OSError):
        stored = ""
    if stored.startswith("float"):
        reasons.append(f"stored as {stored} data")
    return ", ".join(reasons)


@_entry_point("load_labels", {"path": _PATH, "label_table": _PATH | _NONE,
                              "allow_outside_data": _BOOL}, doc=_native_doc(_native.load_labels))
def load_labels(path, label_table=None, allow_outside_data=False):
    labels = _native.load_labels(path, label_table, allow_outside_data)
    why = _not_a_label_map(labels, path)
    if why:
        _warn(f"{_os.fspath(path)} does not look like a label map: {why}; "
              "load_volume reads an image")
    return labels


@_entry_point("info", {"path": _PATH, "series": _OPTIONAL_STR, "allow_outside_data": _BOOL},
              doc=_native_doc(_native.info))
def info(path, series=None, allow_outside_data=False):
    return _native.info(path, series, allow_outside_data)


@_entry_point("set_max_memory", doc=_native_doc(_native.set_max_memory))
def set_max_memory(size):
    return _native.set_max_memory(size)


@_entry_point("mesh", {"smooth": _INT, "decimate": _NUMBER, "progress": _PROGRESS},
              doc=_native_doc(_native.mesh))
def mesh(labels, ids, smooth=20, decimate=1.0, progress=None):
    return _native.mesh(labels, ids, smooth, decimate, progress)


@_entry_point("voxelize", {"kind": _STR, "resolution": _INT, "band": _OPTIONAL_NUMBER,
                           "progress": _PROGRESS}, doc=_native_doc(_native.voxelize))
def voxelize(labels, ids, like=None, kind="distance", resolution=0, band=None, progress=None):
    return _native.voxelize(labels, ids, like, kind, resolution, band, progress)


# The extension's functions that the entry points below replace, kept before they are.
_natives = {f"{cls.__name__}.{name}": getattr(cls, name) for cls, names in [
    (Volume, ["from_array"]), (LabelMap, ["from_array"]),
    (Clip, ["labels", "mesh", "sphere", "box", "cylinder", "plane"]),
    (Tags, ["__init__"]), (Fade, ["__init__"]), (Overlay, ["__init__"]),
    (Scene, ["__init__", "from_preset", "render", "render_turntable", "render_movie", "frames",
             "save_preset"]),
] for name in names}


def _replace(cls, name, checks=None, static=False, hidden=()):
    """Put the entry point `declared` in place of cls.name (a constructor's message names the
    class; its docstring is the class's)."""
    native = _natives.get(f"{cls.__name__}.{name}")
    constructor = name == "__init__"

    def decorate(declared):
        wrapped = _entry_point(cls.__name__ if constructor else f"{cls.__name__}.{name}", checks,
                               doc=cls.__doc__ if constructor or native is None
                               else _native_doc(native), hidden=hidden)(declared)
        wrapped.__name__ = name
        wrapped.__qualname__ = f"{cls.__name__}.{name}"
        setattr(cls, name, staticmethod(wrapped) if static else wrapped)
        return wrapped

    return decorate


# Volume and LabelMap.

@_replace(Volume, "from_array", static=True)
def _(array, affine):
    return _natives["Volume.from_array"](array, affine)


@_replace(Volume, "from_nibabel", {"frame": _OPTIONAL_INT}, static=True)
def _(img, frame=None):
    """A Volume from any nibabel spatial image (Nifti1Image, Nifti2Image, MGHImage, ...).

    The voxels are img.dataobj as numpy gives them (the file's scaling applied), the geometry
    img.affine (voxel -> RAS mm, what volclip uses), so load_volume(path) and
    Volume.from_nibabel(nibabel.load(path)) have the same world_from_voxel. frame: of a 4D image
    (default 0, with a warning). The voxels are converted once, as by Volume.from_array.
    """
    return _volume_from_nibabel(img, frame)


@_replace(LabelMap, "from_array", static=True)
def _(array, affine, names=None, colours=None):
    return _natives["LabelMap.from_array"](array, affine, names, colours)


@_replace(LabelMap, "from_nibabel", static=True)
def _(img, names=None, colours=None):
    """A LabelMap from a nibabel image of integer label ids (see LabelMap.from_array).

    Float data whose values are all whole numbers (nibabel's scaled integers) is accepted and
    converted to uint16; other floats raise Error.
    """
    return _labels_from_nibabel(img, names, colours)


def _affine(self):
    return self.world_from_voxel


def _to_nibabel(self):
    """A nibabel.Nifti1Image of the voxels (np.asarray(self)) and the affine, in mm."""
    import nibabel

    image = nibabel.Nifti1Image(self.array(), self.world_from_voxel)
    image.header.set_xyzt_units("mm")
    return image


def _as_array(self, dtype=None, copy=None):
    """The voxels for numpy (np.asarray(self)): self.array(), (X, Y, Z) as nibabel's
    get_fdata() orders them; a new array each call (so copy= asks for nothing more)."""
    a = self.array()
    return a if dtype is None else a.astype(dtype, copy=False)


def _numpy_dtype(name):
    import numpy as np

    return property(lambda self: np.dtype(name),
                    doc=f"numpy.dtype('{name}'): that of np.asarray(self).")


for _cls, _dtype in [(Volume, "float32"), (LabelMap, "uint16")]:
    _cls.affine = property(_affine, doc="The 4x4 voxel -> world (RAS mm) matrix, float64, as "
                                        "nibabel's img.affine (the same as world_from_voxel).")
    _cls.shape = property(lambda self: tuple(self.dims),
                          doc="(X, Y, Z): voxels along each axis, the shape of np.asarray(self).")
    _cls.dtype = _numpy_dtype(_dtype)
    _cls.__array__ = _as_array
    _cls.to_nibabel = _to_nibabel
del _cls, _dtype
LabelMap.colors = LabelMap.colours


# Clip, Tags, Fade and Overlay.

@_replace(Clip, "labels", _TECHNIQUE, static=True)
def _(labels, technique="depth-peel", mode="cut"):
    return _natives["Clip.labels"](labels, technique, mode)


@_replace(Clip, "mesh", _TECHNIQUE, static=True)
def _(mesh, technique="depth-peel", mode="cut"):
    return _natives["Clip.mesh"](mesh, technique, mode)


@_replace(Clip, "sphere", {"radius": _NUMBER, **_TECHNIQUE}, static=True)
def _(centre, radius, technique="depth-peel", mode="cut"):
    return _natives["Clip.sphere"](centre, radius, technique, mode)


@_replace(Clip, "box", _TECHNIQUE, static=True)
def _(lo, hi, technique="depth-peel", mode="cut"):
    return _natives["Clip.box"](lo, hi, technique, mode)


@_replace(Clip, "cylinder", {"radius": _NUMBER, **_TECHNIQUE}, static=True)
def _(centre, radius, axis="z", technique="depth-peel", mode="cut"):
    return _natives["Clip.cylinder"](centre, radius, axis, technique, mode)


@_replace(Clip, "plane", static=True)
def _(point, normal):
    return _natives["Clip.plane"](point, normal)


for _name, _kind in [("technique", _STR), ("mode", _STR), ("scale", _NUMBER)]:
    _check_property(Clip, _name, _kind)


@_replace(Tags, "__init__", {"untagged": _STR, "boundaries": _STR, "opacity": _NUMBER})
def _(self, labels="all", untagged="shown", colours=None, transfer_functions=None,
      unclipped=None, boundaries="smooth", opacity=1.0, opacities=None, hidden=None):
    _natives["Tags.__init__"](self, labels, untagged, colours, transfer_functions, unclipped,
                              boundaries, opacity, opacities, hidden)


@_replace(Fade, "__init__", {"width": _NUMBER, "context": _NUMBER, "resolution": _INT})
def _(self, labels, width=15.0, context=0.15, resolution=128):
    _natives["Fade.__init__"](self, labels, width, context, resolution)


@_replace(Overlay, "__init__", {"opacity": _NUMBER, "style": _STR, "clipped": _BOOL,
                                "frame": _OPTIONAL_INT})
def _(self, volume, colours="hot", negative_colours="blue-green", threshold=None, opacity=0.5,
      style="blend", clipped=True, frame=None, *, affine=None):
    _natives["Overlay.__init__"](self, volume, colours, negative_colours, threshold, opacity,
                                 style, clipped, frame, affine=affine)


Overlay.colors = Overlay.colours
Overlay.negative_colors = Overlay.negative_colours


# Scene.

_CAMERA = {"azimuth": _NUMBER, "elevation": _NUMBER, "zoom": _NUMBER}


def _scene_data(value, convert):
    # A nibabel image is read as from_nibabel reads it; a Volume, LabelMap or path goes as it is.
    return convert(value) if _is_image(value) and not isinstance(value, (Volume, LabelMap)) \
        else value


@_replace(Scene, "__init__", {
    "volume": _VOLUME, "labels": _LABELS, "tf": _STR, "window": _OPTIONAL_NUMBER,
    "level": _OPTIONAL_NUMBER, "step": _NUMBER, "shading": _BOOL | _NONE,
    "clip_resolution": _INT, "smooth": _INT, "decimate": _NUMBER, "surface_shading": _BOOL,
    "peel_layers": _INT, "progress": _PROGRESS}, hidden=("deprecated",))
def _(self, volume, labels=None, tf="mr-default", clips=None, csg=None, tags=None, fade=None, *,
      overlays=None, window=None, level=None, step=0.5, shading=None, clip_resolution=0,
      smooth=20, decimate=0.0, surface_shading=True, clip_overlay=None,
      peel_layers=_native._default_peel_layers, progress=None, **deprecated):
    # overlay= (the old name of clip_overlay=) goes on to the extension, which warns; None
    # there is "off".
    _natives["Scene.__init__"](
        self, _scene_data(volume, Volume.from_nibabel), _scene_data(labels, LabelMap.from_nibabel),
        tf, clips, csg, tags, fade, overlays=overlays, window=window, level=level, step=step,
        shading=shading, clip_resolution=clip_resolution, smooth=smooth, decimate=decimate,
        surface_shading=surface_shading, clip_overlay=clip_overlay, peel_layers=peel_layers,
        progress=progress, **deprecated)


@_replace(Scene, "from_preset", {"preset": _PATH, "progress": _PROGRESS}, static=True)
def _(preset, progress=None):
    return _natives["Scene.from_preset"](preset, progress)


@_replace(Scene, "render", {**_CAMERA, "renderer": _STR, "alpha": _BOOL, "frame_margin": _NUMBER})
def _(self, size=(512, 512), azimuth=0.0, elevation=0.0, zoom=1.0, background=(0.0, 0.0, 0.0),
      renderer="gpu", alpha=True, target=None, view_up=None, frame=None, frame_margin=1.2):
    return _natives["Scene.render"](self, size, azimuth, elevation, zoom, background, renderer,
                                    alpha, target, view_up, frame, frame_margin)


@_replace(Scene, "render_turntable", {"n": _INT, "elevation": _NUMBER, "zoom": _NUMBER,
                                      "renderer": _STR})
def _(self, n, size=(512, 512), elevation=0.0, zoom=1.0, background=(0.0, 0.0, 0.0),
      renderer="gpu", target=None, view_up=None):
    return _natives["Scene.render_turntable"](self, n, size, elevation, zoom, background,
                                              renderer, target, view_up)


_MOVIE = {"fps": _INT, "fade_in_tags": _BOOL, **_CAMERA}


@_replace(Scene, "render_movie", {**_MOVIE, "path": _PATH, "progress": _PROGRESS})
def _(self, path, turntable=None, duration=None, fps=30, size=(512, 512), keyframes=None,
      sweep_clip_plane=None, sweep_range=None, sweep_clip_translate=None, fade_in_tags=False,
      interpolation=None, azimuth=0.0, elevation=0.0, zoom=1.0, background=(0.0, 0.0, 0.0),
      target=None, view_up=None, progress=None):
    return _natives["Scene.render_movie"](
        self, path, turntable, duration, fps, size, keyframes, sweep_clip_plane, sweep_range,
        sweep_clip_translate, fade_in_tags, interpolation, azimuth, elevation, zoom, background,
        target, view_up, progress)


@_replace(Scene, "frames", _MOVIE)
def _(self, turntable=None, duration=None, fps=30, size=(512, 512), keyframes=None,
      sweep_clip_plane=None, sweep_range=None, sweep_clip_translate=None, fade_in_tags=False,
      interpolation=None, azimuth=0.0, elevation=0.0, zoom=1.0, background=(0.0, 0.0, 0.0),
      target=None, view_up=None):
    return _natives["Scene.frames"](
        self, turntable, duration, fps, size, keyframes, sweep_clip_plane, sweep_range,
        sweep_clip_translate, fade_in_tags, interpolation, azimuth, elevation, zoom, background,
        target, view_up)


@_replace(Scene, "save_preset", {"path": _PATH})
def _(self, path):
    return _natives["Scene.save_preset"](self, path)


for _name in __all__:
    try:
        globals()[_name].__module__ = "volclip"
    except (AttributeError, TypeError):
        pass
del _name, _kind
