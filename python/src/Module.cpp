// The volclip Python module: errors, the segmentation functions (mesh, voxelize), info, and
// the registration of the classes.

#include "Bindings.h"

#include "volclip/io/ClipVolume.h"
#include "volclip/scene/ImageInfo.h"
#include "volclip/segmentation/ClipField.h"
#include "volclip/segmentation/LabelSelection.h"
#include "volclip/segmentation/Mask.h"
#include "volclip/segmentation/MeshCheck.h"
#include "volclip/segmentation/Resample.h"
#include "volclip/segmentation/Surface.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <limits>

namespace volclip::python {

namespace {

const PyLabelMap& labelsOf(const py::object& object)
{
    if (!py::isinstance<PyLabelMap>(object))
        throw py::type_error("labels: expected a volclip.LabelMap (load_labels or "
                             "LabelMap.from_array)");
    return *object.cast<std::shared_ptr<PyLabelMap>>();
}

/// volclip.Error, and how the libraries' exceptions reach Python.
void addErrors(py::module_& m)
{
    // Errors: volclip.Error (a ValueError) for bad input, with the command line's message.
    static py::exception<Error> error(m, "Error", PyExc_ValueError);
    error.doc() = "Bad input (a file, an array, an argument): the message is the one line the "
                  "command line prints. A subclass of ValueError.";
    // Warnings of the libraries come as UserWarning after a call's work (warnHeld), none of a
    // call that fails.
    holdWarnings(true);
    py::register_exception_translator([](std::exception_ptr p) {
        discardWarnings();
        try {
            if (p) std::rethrow_exception(p);
        } catch (const FileMissing& e) {
            const py::object exception = py::reinterpret_borrow<py::object>(
                PyExc_FileNotFoundError)(ENOENT, "No such file or directory", e.path().string());
            PyErr_SetObject(PyExc_FileNotFoundError, exception.ptr());
        } catch (const Error& e) {
            error(oneLine(e.what()).c_str());
        } catch (const InternalError& e) {
            const std::string message = e.what();
            const std::size_t end = message.find('\n');
            PyErr_SetString(PyExc_RuntimeError,
                            (oneLine(message.substr(0, end)) +
                             (end == std::string::npos ? "" : message.substr(end)))
                                .c_str());
        } catch (const std::bad_alloc&) {
            // What no reader's own check caught (they refuse what a header claims first): a
            // volclip.Error, never a MemoryError, as for every input too large.
            error("out of memory: the data or the picture needs more memory than this process "
                  "may have (volclip.set_max_memory limits what a file may ask for)");
        } catch (const scene::Cancelled&) {
            PyErr_SetString(PyExc_RuntimeError, "the build was cancelled");
        } catch (const py::cast_error& e) {
            // A Python value of the wrong type where the C++ side converts it.
            PyErr_SetString(PyExc_TypeError, e.what());
        }
    });
}

/// mesh and voxelize: the segmentation library's label map -> surface and clip volume.
void addSegmentationFunctions(py::module_& m)
{
    m.def(
        "mesh",
        [](const py::object& labelsObject, const py::object& idsObject, int smooth, double decimate,
           const py::object& progress) {
            const PyLabelMap& labels = labelsOf(labelsObject);
            if (smooth < 0 || smooth > 1000) throw Error("smooth: must be 0..1000");
            if (!(decimate >= 0.001 && decimate <= 1.0)) throw Error("decimate: must be 0.001..1");
            const std::vector<std::uint16_t> ids = resolveLabels(
                labelChoiceFrom(idsObject, "ids", false), labels.tableOrNull(), labels.name, "ids");
            requireLabelsPresent(ids, labels, "ids");
            ProgressBridge bridge(progress);
            io::Mesh mesh;
            try {
                py::gil_scoped_release release;
                bridge.report("mask", 0.0);
                const segmentation::Mask mask = segmentation::maskOfLabels(*labels.map, ids);
                bridge.report("surface", 0.1);
                segmentation::SurfaceOptions options;
                options.smoothIterations = smooth;
                // Between its steps too, so that Ctrl-C (checked at each report) stops it soon.
                options.progress = [&](double fraction) {
                    bridge.report("surface", 0.1 + 0.6 * fraction);
                };
                mesh = segmentation::surfaceFromMask(mask, options);
                if (decimate < 1.0) {
                    bridge.report("decimating", 0.7);
                    mesh = segmentation::decimateMesh(mesh, decimate, [&](double fraction) {
                        bridge.report("decimating", 0.7 + 0.3 * fraction);
                    });
                }
                bridge.report("done", 1.0);
            } catch (const scene::Cancelled&) {
                bridge.rethrowIfFailed();
                throw;
            }
            warnHeld();
            return meshArrays(mesh);
        },
        py::arg("labels"), py::arg("ids"), py::arg("smooth") = 20, py::arg("decimate") = 1.0,
        py::arg("progress") = py::none(), R"doc(
The closed, outward surface of the union of labels, in world mm: what `volclip mesh` writes.

labels: a LabelMap; ids: label ids or names (of its table).
smooth: windowed-sinc smoothing iterations (0..1000); decimate: fraction of triangles kept
    (0.001..1, quadric decimation).
progress: progress(stage, fraction), as for Scene.

Returns (vertices, faces): float64 (N, 3) world mm and int32 (M, 3) vertex indices,
counter-clockwise seen from outside. Runs without the GIL.
)doc");

    m.def(
        "voxelize",
        [](const py::object& labelsObject, const py::object& idsObject, const py::object& like,
           const std::string& kind, int resolution, std::optional<double> band,
           const py::object& progress) {
            const PyLabelMap& labels = labelsOf(labelsObject);
            io::Grid grid;
            if (py::isinstance<PyVolume>(like))
                grid = like.cast<std::shared_ptr<PyVolume>>()->volume->grid;
            else if (py::isinstance<PyLabelMap>(like))
                grid = like.cast<std::shared_ptr<PyLabelMap>>()->map->grid;
            else if (like.is_none())
                grid = labels.map->grid;
            else
                throw py::type_error("like: expected a volclip.Volume or LabelMap whose grid the "
                                     "field takes");
            if (kind != "distance" && kind != "binary")
                throw Error("kind " + kind + ": expected one of binary, distance");
            if (resolution != 0 && (resolution < 2 || resolution > 2048))
                throw Error("resolution: must be 2..2048 (0: the grid of like)");
            if (band && !(std::isfinite(*band) && *band > 0.0)) throw Error("band: must be > 0");
            const std::vector<std::uint16_t> ids = resolveLabels(
                labelChoiceFrom(idsObject, "ids", false), labels.tableOrNull(), labels.name, "ids");
            requireLabelsPresent(ids, labels, "ids");
            ProgressBridge bridge(progress);
            std::shared_ptr<io::Volume> out;
            try {
                py::gil_scoped_release release;
                if (resolution > 0) grid = segmentation::gridWithResolution(grid, resolution);
                const glm::dvec3 spacing = grid.spacingMm();
                const float bandMm =
                    band ? float(*band) : float(4.0 * std::min({spacing.x, spacing.y, spacing.z}));
                bridge.report("resampling", 0.0);
                const io::LabelMap onGrid = segmentation::resampleNearest(*labels.map, grid);
                bridge.report("distance field", 0.2);
                const segmentation::DistanceField field =
                    segmentation::distanceFromMask(segmentation::maskOfLabels(onGrid, ids), bandMm);
                const io::ClipVolume clip = segmentation::clipFieldFrom(
                    field, kind == "binary" ? segmentation::ClipFieldKind::Binary
                                            : segmentation::ClipFieldKind::Distance);
                io::RawImage image;
                image.grid = clip.grid;
                image.type = io::ScalarType::UInt8;
                image.bytes = clip.values;
                out = std::make_shared<io::Volume>(io::volumeFromRaw(image, "voxelize"));
                bridge.report("done", 1.0);
            } catch (const scene::Cancelled&) {
                bridge.rethrowIfFailed();
                throw;
            }
            warnHeld();
            return wrapVolume(std::move(out), "voxelize");
        },
        py::arg("labels"), py::arg("ids"), py::arg("like") = py::none(),
        py::arg("kind") = "distance", py::arg("resolution") = 0, py::arg("band") = py::none(),
        py::arg("progress") = py::none(), R"doc(
The clip field of labels on a grid: what `volclip voxelize --labels` writes, as a Volume of
uint8 values (binary: 255 inside, 0 outside; distance: 128 on the surface, growing inwards,
over a band of `band` mm, default 4 voxels of the grid).

labels: a LabelMap; ids: label ids or names. like: the Volume (or LabelMap) whose grid the
field takes (default the label map's); resolution: voxels along the longest side instead.
kind: "distance" or "binary". progress: as for Scene. Runs without the GIL.
)doc");
}

/// set_max_memory and get_max_memory.
void addReadLimitFunctions(py::module_& m)
{
    m.def(
        "set_max_memory",
        [](const py::object& size) {
            io::ReadLimits limits = io::readLimits();
            if (size.is_none()) {
                limits.maxDecodedBytes = io::ReadLimits::kDefaultMaxDecodedBytes;
            } else if (py::isinstance<py::str>(size)) {
                const std::string text = size.cast<std::string>();
                const auto bytes = io::parseMemorySize(text);
                if (!bytes)
                    throw Error("set_max_memory: '" + text +
                                "' is not a memory size (examples: '2G', '512M', 1073741824)");
                limits.maxDecodedBytes = *bytes;
            } else if (py::isinstance<py::int_>(size) && !py::isinstance<py::bool_>(size)) {
                // Past 2^63 bytes is no memory size (and no C++ integer takes it).
                if (size.attr("__gt__")(py::int_(std::numeric_limits<long long>::max()))
                        .cast<bool>())
                    throw Error("set_max_memory: " + std::string(py::str(size)) +
                                " bytes is more than any machine has");
                const long long bytes = size.cast<long long>();
                if (bytes < 1) throw Error("set_max_memory: must be positive");
                limits.maxDecodedBytes = std::uint64_t(bytes);
            } else {
                throw py::type_error(
                    "set_max_memory: expected a number of bytes (int) or a size "
                    "such as '2G' (str), got " +
                    std::string(py::str(py::type::handle_of(size).attr("__name__"))));
            }
            io::setReadLimits(limits);
        },
        py::arg("size"), R"doc(
Set the largest decoded image (voxel data of a volume or a DICOM series, a surface's arrays) a
file may make volclip allocate: bytes (int) or a size such as "2G", "512M", "1.5GiB"; None
restores the default of 1 GiB. Larger files are refused with volclip.Error before anything is
allocated. The environment variable VOLCLIP_MAX_MEMORY sets it at import; the command line's
flag is --max-memory.
)doc");
    m.def(
        "get_max_memory", [] { return io::readLimits().maxDecodedBytes; },
        "The largest decoded image a file may ask for, in bytes (set_max_memory).");
}

/// info: what `volclip info --json` prints.
void addInfo(py::module_& m)
{
    m.def(
        "info",
        [](const py::object& pathObject, std::optional<std::string> series, bool allowOutsideData) {
            const fs::path path = pathFrom(pathObject, "info");
            requireExists(path);
            std::string json;
            {
                py::gil_scoped_release release;
                const io::ScopedReadLimits limits(readLimitsFor(allowOutsideData));
                json = scene::imageInfoJson(path, series.value_or(""));
            }
            warnHeld();
            // Valid UTF-8: text from files that is not (a Latin-1 DICOM description) has U+FFFD
            // in place of its bad bytes.
            return py::module_::import("json").attr("loads")(json);
        },
        py::arg("path"), py::arg("series") = py::none(), py::arg("allow_outside_data") = false,
        R"doc(
What `volclip info --json PATH` prints, as a dict: file, format, dims, spacing,
world_from_voxel (16 numbers, row by row), geometry_source, type, range, frames, and for
integer images labels (the count) and label_names; a DICOM folder of several series gives
{"file", "format", "series": [...]}, a 3D Slicer segmentation its segments, and a mesh
(.stl .obj .ply .off .gii, FreeSurfer surfaces) its vertices, triangles, closed, manifold, ...

allow_outside_data: let a header name data outside its own folder (as load_volume).
)doc");
}

} // namespace

} // namespace volclip::python

using namespace volclip;
using namespace volclip::python;

PYBIND11_MODULE(_volclip, m)
{
    m.doc() = "The C++ extension of the volclip package (see help(volclip)).";
    m.attr("__version__") = VOLCLIP_VERSION;

    addErrors(m);
    addData(m);
    addClip(m);
    addTags(m);
    addFade(m);
    addOverlay(m);
    addScene(m);

    // An unusable VOLCLIP_MAX_MEMORY leaves the default limit, and says so.
    try {
        io::checkMaxMemoryVariable();
    } catch (const Error& e) {
        if (PyErr_WarnEx(PyExc_UserWarning,
                         (std::string(e.what()) + "; the limit stays 1 GiB").c_str(), 1) < 0)
            throw py::error_already_set();
    }

    addSegmentationFunctions(m);
    addReadLimitFunctions(m);
    addInfo(m);
}
