// volclip.Overlay: a statistical map or a second modality shown in colour on a Scene's anatomy
// (issue 31), from a file, a Volume, a nibabel image or a numpy array.

#include "SceneParts.h"

#include "volclip/render/Overlay.h"

#include <cmath>
#include <limits>

namespace volclip::python {

namespace {

std::string typeName(const py::handle& object)
{
    return py::str(py::type::handle_of(object).attr("__name__")).cast<std::string>();
}

/// A real number (int, float, numpy scalar; not bool, not str), or TypeError naming `what`.
double numberFrom(const py::handle& object, const std::string& what)
{
    const bool number = !PyBool_Check(object.ptr()) && !py::isinstance<py::str>(object) &&
                        (PyFloat_Check(object.ptr()) || PyIndex_Check(object.ptr()) ||
                         py::hasattr(object, "__float__"));
    if (!number) throw py::type_error(what + ": expected a number, got " + typeName(object));
    return py::float_(py::reinterpret_borrow<py::object>(object)).cast<double>();
}

/// A colour map name or a colour table file, as OverlaySpec::colours holds it. A name wins
/// over a file of that name in the working folder, as on the command line.
std::string colourMapFrom(const py::handle& object, const std::string& what)
{
    if (py::isinstance<py::str>(object)) {
        const std::string text = object.cast<std::string>();
        if (valueNamed<render::ColourMapName>(text)) return text;
        std::error_code error;
        if (!text.empty() && fs::is_regular_file(text, error)) return text;
        // A typo of a name is likelier than a missing file: say both.
        throw Error(what + " " + text + ": neither a colour map (" +
                    nameList<render::ColourMapName>() +
                    ") nor a colour table file (.lut, or a CSV of value,#rrggbb)");
    }
    if (py::hasattr(object, "__fspath__")) {
        const fs::path path = pathFrom(object, what.c_str());
        requireExists(path);
        return path.string();
    }
    throw py::type_error(what + ": expected a colour map name (" +
                         nameList<render::ColourMapName>() +
                         ") or a colour table file (str or os.PathLike), got " + typeName(object));
}

std::optional<int> frameFrom(const py::handle& object)
{
    if (object.is_none()) return std::nullopt;
    if (PyBool_Check(object.ptr()) || !PyIndex_Check(object.ptr()))
        throw py::type_error("frame: expected an int or None, got " + typeName(object));
    const long long frame = object.cast<long long>();
    if (frame < 0 || frame > std::numeric_limits<int>::max())
        throw Error("frame " + std::to_string(frame) + ": must be >= 0 (frames count from 0)");
    return int(frame);
}

/// The values of an array (any shape and dtype Volume.from_array takes, NaN allowed) as an
/// overlay volume on the grid of `worldFromVoxel`. Copied without the GIL.
std::shared_ptr<const render::OverlayVolume>
overlayFromArray(const py::array& array, const glm::dmat4& worldFromVoxel, const std::string& what)
{
    const io::RawImage raw = rawFromArray(array, worldFromVoxel, what, false);
    requireMemory(raw.bytes.size() + raw.grid.voxelCount() * sizeof(float), what);
    auto volume = std::make_shared<render::OverlayVolume>();
    std::size_t infinite = raw.grid.voxelCount();
    {
        py::gil_scoped_release release;
        volume->grid = raw.grid;
        volume->values.resize(raw.grid.voxelCount());
        for (std::size_t i = 0; i < volume->values.size(); ++i) {
            // float64 beyond float32's range turns infinite here, and is refused with Inf.
            const float value = float(raw.value(i));
            volume->values[i] = value;
            if (std::isinf(value) && infinite == volume->values.size()) infinite = i;
        }
        render::summarize(*volume);
    }
    if (infinite != volume->values.size()) {
        const glm::ivec3 d = raw.grid.dims;
        const std::size_t x = infinite % std::size_t(d.x);
        const std::size_t y = infinite / std::size_t(d.x) % std::size_t(d.y);
        const std::size_t z = infinite / (std::size_t(d.x) * std::size_t(d.y));
        throw Error(what + ": voxel (" + std::to_string(x) + ", " + std::to_string(y) + ", " +
                    std::to_string(z) +
                    ") is infinite or beyond float32's range; NaN marks voxels without a value");
    }
    return volume;
}

/// A Volume's values as an overlay: its file when it has one (read again by the scene as
/// `volclip render --overlay` reads it, in full float precision), else its stored form in
/// scanner units (exact for integer images, quantized to 16 bits for floats).
void setFromVolume(PyOverlay& o, const PyVolume& v, const std::optional<int>& frame)
{
    if (frame)
        throw Error("frame: a Volume has its frame already; load_volume(path, frame=N) picks "
                    "another, or give the path here with frame=N");
    // A DICOM folder's series has no name in an overlay's spec: its values go in memory.
    if (!v.path.empty() && v.series.empty()) {
        o.spec.file = v.path;
        o.spec.frame = v.frames > 1 ? std::optional<int>(v.frame.value_or(0)) : v.frame;
        o.frame = o.spec.frame;
        o.source = "Volume " + v.name;
        return;
    }
    const io::Volume& volume = *v.volume;
    auto values = std::make_shared<render::OverlayVolume>();
    {
        py::gil_scoped_release release;
        values->grid = volume.grid;
        values->values.resize(volume.stored.size());
        for (std::size_t i = 0; i < volume.stored.size(); ++i)
            values->values[i] = float(volume.intensity(volume.stored[i]));
        render::summarize(*values);
    }
    o.spec.data = std::move(values);
    o.frame = v.frame;
    o.spec.file = "Volume " + v.name;
    o.source = o.spec.file.string();
}

/// Whatever Overlay(volume) is given: a Volume, a path, a numpy array with an affine, or a
/// nibabel image (anything with .affine and .dataobj or .get_fdata()).
void setSource(PyOverlay& o, const py::object& object, const std::optional<int>& frame,
               const py::object& affine)
{
    const bool array = py::isinstance<py::array>(object);
    if (!affine.is_none() && !array)
        throw py::type_error("affine: only for a numpy array (a " + typeName(object) +
                             " has its own geometry)");
    if (py::isinstance<PyVolume>(object)) {
        setFromVolume(o, *object.cast<std::shared_ptr<PyVolume>>(), frame);
        return;
    }
    if (isPathLike(object)) {
        const fs::path path = pathFrom(object, "volume");
        requireExists(path);
        o.spec.file = path;
        o.spec.frame = frame;
        o.frame = frame;
        o.source = path.string();
        return;
    }
    if (array) {
        if (affine.is_none())
            throw py::type_error("affine: an Overlay of a numpy array needs affine= (4x4, voxel "
                                 "-> world RAS mm)");
        if (frame)
            throw Error("frame: only for a file or a nibabel image; of a 4D array, give one "
                        "frame: array[..., t]");
        o.spec.data =
            overlayFromArray(object.cast<py::array>(), affineFrom(affine, "affine"), "array");
        o.spec.file = "array";
        o.source = "array";
        return;
    }
    if (py::hasattr(object, "affine") &&
        (py::hasattr(object, "dataobj") || py::hasattr(object, "get_fdata"))) {
        // The same reading of a nibabel image as Volume.from_nibabel's (volclip/__init__.py).
        const py::tuple parts = py::module_::import("volclip").attr("_image_parts")(
            object, frame ? py::cast(*frame) : py::none(), py::arg("frame_required") = true);
        std::string name = "nibabel image";
        if (py::hasattr(object, "get_filename")) {
            const py::object file = object.attr("get_filename")();
            if (!file.is_none()) name += " " + py::str(file).cast<std::string>();
        }
        o.spec.data = overlayFromArray(py::array::ensure(parts[0]),
                                       affineFrom(parts[1], name + " affine"), name);
        o.spec.file = name;
        o.source = name;
        o.frame = frame;
        return;
    }
    throw py::type_error("volume: expected a volclip.Volume, a path (str or os.PathLike), a "
                         "nibabel image or a numpy array (with affine=), got " +
                         typeName(object));
}

void setThreshold(PyOverlay& o, const py::object& threshold)
{
    if (threshold.is_none()) return;
    const char* expected = "threshold: expected a number LO or a pair (LO, HI)";
    double low = 0.0;
    std::optional<double> high;
    if (py::isinstance<py::str>(threshold) || PyBool_Check(threshold.ptr())) {
        throw py::type_error(std::string(expected) + ", got " + typeName(threshold));
    } else if (py::isinstance<py::sequence>(threshold) && !py::hasattr(threshold, "__float__")) {
        const py::sequence pair = threshold.cast<py::sequence>();
        if (pair.size() != 2)
            throw Error(std::string(expected) + ", got " + std::to_string(pair.size()) + " values");
        low = numberFrom(pair[0], "threshold LO");
        high = numberFrom(pair[1], "threshold HI");
    } else {
        low = numberFrom(threshold, "threshold");
    }
    if (!std::isfinite(low) || (high && !std::isfinite(*high)))
        throw Error("threshold: NaN or Inf");
    if (low < 0.0)
        throw Error("threshold " + scene::formatNumbers({low}) +
                    ": must be >= 0 (it applies to |value|: values below -LO take "
                    "negative_colours)");
    if (high && *high < low)
        throw Error("threshold (" + scene::formatNumbers({low, *high}) + "): HI must be >= LO");
    o.spec.low = float(low);
    o.threshold = PyOverlay::Threshold::Low;
    if (high) {
        o.spec.high = float(*high);
        o.threshold = PyOverlay::Threshold::LowHigh;
    }
}

py::object thresholdOf(const PyOverlay& o)
{
    switch (o.threshold) {
    case PyOverlay::Threshold::None: return py::none();
    case PyOverlay::Threshold::Low: return py::float_(*o.spec.low);
    case PyOverlay::Threshold::LowHigh: return py::make_tuple(*o.spec.low, *o.spec.high);
    }
    return py::none();
}

std::string reprOf(const PyOverlay& o)
{
    std::string text = "<volclip.Overlay of " + o.source;
    if (o.frame) text += " frame " + std::to_string(*o.frame);
    text += ", colours " + o.spec.colours + "/" + o.spec.negativeColours;
    if (o.spec.low) {
        text += ", threshold " + scene::formatNumbers({*o.spec.low});
        if (o.spec.high) text += ".." + scene::formatNumbers({*o.spec.high});
    }
    text += ", opacity " + scene::formatNumbers({o.spec.opacity});
    text += std::string(", ") + nameOf(o.spec.mode);
    if (!o.spec.clipped) text += ", unclipped";
    return text + ">";
}

} // namespace

void addOverlay(py::module_& m)
{
    py::class_<PyOverlay, std::shared_ptr<PyOverlay>>(m, "Overlay", R"doc(
An overlay: a statistical map (an fMRI z-map) or a second modality (a PET) shown in colour on a
Scene's anatomy, on its own grid (never resampled onto the volume's), as `volclip render
--overlay` shows it. Give it to Scene(..., overlays=[...]) (at most 4, later ones over earlier).

volume: the overlay's values:
    a path (str or os.PathLike): read by the scene as `--overlay FILE` reads it;
    a Volume: its file when load_volume read one (the float values of the file, not the 16-bit
        stored form), else its voxels in scanner units;
    a nibabel image (anything with .affine and .dataobj or .get_fdata()): its data as float32
        (the file's scaling applied), placed by img.affine (voxel -> RAS mm), as
        Volume.from_nibabel reads it;
    a numpy array (X, Y, Z) with affine= (4x4 voxel -> world RAS mm).
    NaN marks voxels without a value (outside a statistical map's mask): they are transparent.
colours: the colour map of values >= 0: hot, cool, viridis, red-yellow, blue-green, grey, or a
    colour table file (.lut, or a CSV of value,#rrggbb).
negative_colours: the colour map of values < 0, by |value|.
threshold: LO, or (LO, HI): |value| below LO is transparent, from LO to HI the map runs from
    its first colour to its last, above HI it saturates. Default: LO half the largest |value|,
    HI the largest.
opacity: 0..1, per voxel's length of the anatomy.
style: "blend" (mixed with the anatomy sample by sample) or "on-top" (its own ray, drawn over
    the anatomy's picture: visible through it).
clipped: False: the scene's clip objects leave the overlay whole.
frame: of a 4D file or nibabel image, the frame to show (required there).

The values given in memory are copied once, as float32 (without the GIL); the array or image
is not kept. Bad arguments raise volclip.Error (a ValueError) or TypeError naming the argument;
a path that is not there raises FileNotFoundError.
)doc")
        .def(py::init([](const py::object& volume, const py::object& colours,
                         const py::object& negativeColours, const py::object& threshold,
                         const py::object& opacity, const py::object& style,
                         const py::object& clipped, const py::object& frame,
                         const py::object& affine) {
                 auto o = std::make_shared<PyOverlay>();
                 o->spec.colours = colourMapFrom(colours, "colours");
                 o->spec.negativeColours = colourMapFrom(negativeColours, "negative_colours");
                 setThreshold(*o, threshold);
                 const double alpha = numberFrom(opacity, "opacity");
                 if (!(alpha >= 0.0 && alpha <= 1.0))
                     throw Error("opacity " + scene::formatNumbers({alpha}) + ": must be 0..1");
                 o->spec.opacity = float(alpha);
                 if (!py::isinstance<py::str>(style))
                     throw py::type_error("style: expected \"blend\" or \"on-top\", got " +
                                          typeName(style));
                 o->spec.mode = named<render::OverlayMode>(style.cast<std::string>(), "style");
                 if (!PyBool_Check(clipped.ptr()) && typeName(clipped) != "bool_") // numpy.bool_
                     throw py::type_error("clipped: expected True or False, got " +
                                          typeName(clipped));
                 o->spec.clipped = py::bool_(clipped);
                 // The values last: checking the cheap arguments first spares a copy.
                 setSource(*o, volume, frameFrom(frame), affine);
                 return o;
             }),
             py::arg("volume"), py::arg("colours") = "hot",
             py::arg("negative_colours") = "blue-green", py::arg("threshold") = py::none(),
             py::arg("opacity") = 0.5, py::arg("style") = "blend", py::arg("clipped") = true,
             py::arg("frame") = py::none(), py::kw_only(), py::arg("affine") = py::none())
        .def_property_readonly(
            "name", [](const PyOverlay& o) { return o.source; },
            "Where the values come from: the file, \"Volume FILE\", \"nibabel image FILE\" or "
            "\"array\".")
        .def_property_readonly(
            "file",
            [](const PyOverlay& o) -> py::object {
                if (o.spec.data) return py::none();
                return py::str(o.spec.file.string());
            },
            "The file the scene reads the values from, or None when they are in memory.")
        .def_property_readonly(
            "dims",
            [](const PyOverlay& o) -> py::object {
                if (!o.spec.data) return py::none();
                const glm::ivec3 d = o.spec.data->grid.dims;
                return py::make_tuple(d.x, d.y, d.z);
            },
            "Voxels along each axis (X, Y, Z) of values in memory; None for a file (read by "
            "the scene).")
        .def_property_readonly(
            "world_from_voxel",
            [](const PyOverlay& o) -> py::object {
                if (!o.spec.data) return py::none();
                return matrixArray(o.spec.data->grid.worldFromVoxel);
            },
            "The 4x4 voxel -> world (RAS mm) matrix of values in memory (a new numpy array); "
            "None for a file.")
        .def(
            "array",
            [](const PyOverlay& o) -> py::object {
                if (!o.spec.data) return py::none();
                return volumeArray(o.spec.data->grid.dims, o.spec.data->values);
            },
            "The values in memory as a new float32 array (X, Y, Z) (Fortran order: x fastest, "
            "as volclip holds them), NaN where there is none; None for a file.")
        .def_property_readonly(
            "colours", [](const PyOverlay& o) { return o.spec.colours; },
            "The colour map (or colour table file) of values >= 0.")
        .def_property_readonly(
            "negative_colours", [](const PyOverlay& o) { return o.spec.negativeColours; },
            "The colour map (or colour table file) of values < 0.")
        .def_property_readonly("threshold", &thresholdOf,
                               "None (the default thresholds), LO, or (LO, HI), as given.")
        .def_property_readonly(
            "opacity", [](const PyOverlay& o) { return o.spec.opacity; },
            "Opacity per voxel's length of the anatomy, 0..1.")
        .def_property_readonly(
            "style", [](const PyOverlay& o) { return std::string(nameOf(o.spec.mode)); },
            "\"blend\" or \"on-top\".")
        .def_property_readonly(
            "clipped", [](const PyOverlay& o) { return o.spec.clipped; },
            "Whether the scene's clip objects remove parts of it.")
        .def_property_readonly(
            "frame", [](const PyOverlay& o) { return o.frame; },
            "The frame shown of a 4D file or image, or None.")
        .def("__repr__", &reprOf);
}

} // namespace volclip::python
