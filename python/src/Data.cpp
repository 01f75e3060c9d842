// volclip.Volume, volclip.LabelMap, load_volume, load_labels.

#include "Bindings.h"

#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"

#include <cstring>

namespace volclip::python {

namespace {

py::tuple dimsOf(const io::Grid& grid)
{
    return py::make_tuple(grid.dims.x, grid.dims.y, grid.dims.z);
}

py::tuple spacingOf(const io::Grid& grid)
{
    const glm::dvec3 s = grid.spacingMm();
    return py::make_tuple(s.x, s.y, s.z);
}

/// A numpy array, or a (nested) list or tuple numpy makes one of; TypeError on one line else.
py::array arrayArgument(const py::object& object, const std::string& what)
{
    if (py::isinstance<py::array>(object)) return object.cast<py::array>();
    if (py::isinstance<py::list>(object) || py::isinstance<py::tuple>(object))
        return py::module_::import("numpy").attr("asarray")(object).cast<py::array>();
    throw py::type_error(what + ": expected a numpy array of shape (X, Y, Z), got " +
                         std::string(py::str(py::type::handle_of(object).attr("__name__"))));
}

/// A key of LabelMap.from_array's names= or colours=: a label id, which the new map's table is
/// made from (there is no table yet to look a name up in).
std::uint16_t idKeyFrom(const py::handle& key, const std::string& labelsName,
                        const std::string& what)
{
    if (!PyIndex_Check(key.ptr()) || PyBool_Check(key.ptr()))
        throw py::type_error(
            what + ": the keys are label ids (ints 1..65535) of the array, got " +
            std::string(py::repr(key)) + " (" +
            py::str(py::type::handle_of(key).attr("__name__")).cast<std::string>() +
            "): {id: " + (what == "names" ? "name" : "colour") + "}");
    return labelIdFrom(key, nullptr, labelsName, what);
}

void warn(const std::string& message)
{
    warnUser(PyExc_UserWarning, message);
}

std::string dimsText(const io::Grid& grid)
{
    return std::to_string(grid.dims.x) + "x" + std::to_string(grid.dims.y) + "x" +
           std::to_string(grid.dims.z);
}

} // namespace

std::shared_ptr<PyVolume> wrapVolume(std::shared_ptr<const io::Volume> volume, std::string name)
{
    auto out = std::make_shared<PyVolume>();
    out->volume = std::move(volume);
    out->name = std::move(name);
    return out;
}
namespace {

/// volclip.Volume: from_array, from_nibabel, its grid and values.
void addVolume(py::module_& m)
{
    py::class_<PyVolume, std::shared_ptr<PyVolume>> volume(m, "Volume", R"doc(
A scalar MR (or CT) volume on a voxel grid placed in the world (RAS millimetres).

volclip keeps the voxels in its 16-bit stored form (what the GPU samples): integer images whose
values span at most 65 536 steps exactly, others quantized linearly over their range. Make one
with load_volume(path), Volume.from_array(array, affine) or Volume.from_nibabel(img).
)doc");
    volume
        .def_static(
            "from_array",
            [](const py::object& object, const py::object& affine) {
                const py::array array = arrayArgument(object, "array");
                const glm::dmat4 worldFromVoxel = affineFrom(affine, "affine");
                io::RawImage raw = rawFromArray(array, worldFromVoxel, "array", false);
                std::shared_ptr<io::Volume> out;
                {
                    py::gil_scoped_release release;
                    out = std::make_shared<io::Volume>(io::volumeFromRaw(raw, "array"));
                }
                return wrapVolume(std::move(out), "array");
            },
            py::arg("array"), py::arg("affine"), R"doc(
A volume from a numpy array.

array: 3D, shape (X, Y, Z), voxel [i, j, k] at affine @ (i, j, k, 1); any numeric dtype (bool,
    8/16/32/64-bit integers, float16/32/64), C or Fortran order or any strides. Values are in
    scanner units; NaN or Inf is an Error.
affine: 4x4 voxel -> world matrix, RAS millimetres (nibabel's img.affine).

In C++ and without the GIL, the array is first copied as it is (same value type, x fastest)
into an intermediate image, which is then converted into volclip's 16-bit stored form (a new
buffer) and freed: two passes, and for a while both copies in memory. The array is not kept or
changed. Integers spanning at most 65 536 values are stored exactly, wider integers and floats
quantized linearly over their range. Fortran-ordered arrays are read in order; other layouts
are transposed while copying. (float16, long double and byte-swapped arrays are first converted
by numpy, one more copy.)

Raises volclip.Error for an array that is not 3D, has an empty axis or more than 2^31 voxels,
needs more memory than the process may use (checked before anything is allocated), holds
NaN/Inf, or an affine that is not 4x4, not finite or singular; TypeError for a non-numeric dtype.
)doc")
        .def_property_readonly(
            "dims", [](const PyVolume& v) { return dimsOf(v.volume->grid); },
            "Voxels along each axis, (X, Y, Z).")
        .def_property_readonly(
            "spacing", [](const PyVolume& v) { return spacingOf(v.volume->grid); },
            "Length in mm of one voxel step along each axis.")
        .def_property_readonly(
            "world_from_voxel",
            [](const PyVolume& v) { return matrixArray(v.volume->grid.worldFromVoxel); },
            "The 4x4 voxel -> world (RAS mm) matrix, a new numpy array.")
        .def_property_readonly(
            "range",
            [](const PyVolume& v) {
                return py::make_tuple(v.volume->minValue, v.volume->maxValue);
            },
            "(min, max) intensity in scanner units.")
        .def_property_readonly(
            "name", [](const PyVolume& v) { return v.name; },
            "The file it was read from, or \"array\".")
        .def(
            "array",
            [](const PyVolume& v) {
                const io::Volume& vol = *v.volume;
                std::vector<float> values(vol.stored.size());
                {
                    py::gil_scoped_release release;
                    for (std::size_t i = 0; i < values.size(); ++i)
                        values[i] = float(vol.intensity(vol.stored[i]));
                }
                return volumeArray(vol.grid.dims, values);
            },
            R"doc(
The voxels in scanner units as a new float32 array of shape (X, Y, Z) (Fortran order: x
fastest, as volclip stores them). Each call makes a new array; changing it changes nothing
here. Values are those of the 16-bit stored form (exact for integer images).
)doc")
        .def("__repr__", [](const PyVolume& v) {
            return "<volclip.Volume " + dimsText(v.volume->grid) + " from " + v.name + ">";
        });
}

/// load_volume.
void addLoadVolume(py::module_& m)
{
    m.def(
        "load_volume",
        [](const py::object& pathObject, std::optional<int> frame,
           std::optional<std::string> series, bool allowOutsideData) {
            const fs::path path = pathFrom(pathObject, "load_volume");
            requireExists(path);
            if (frame && *frame < 0)
                throw Error(path.string() + ": frame=" + std::to_string(*frame) +
                            ": must be >= 0 (frames count from 0)");
            auto out = std::make_shared<PyVolume>();
            int frames = 1;
            {
                py::gil_scoped_release release;
                const io::ScopedReadLimits limits(readLimitsFor(allowOutsideData));
                const io::RawImage raw = io::readImage(
                    path, io::ImageReadOptions{frame.value_or(0), series.value_or("")});
                frames = raw.frames;
                io::Volume loaded = io::volumeFromRaw(raw, path.string());
                // As the CLI does: FreeSurfer surfaces without a footer are placed by the c_ras
                // of the MGH/MGZ volume they belong to.
                if (io::isFreeSurferVolumePath(path))
                    loaded.surfaceCentreRas = io::freeSurferCentreRas(raw.grid);
                out->volume = std::make_shared<io::Volume>(std::move(loaded));
            }
            out->name = path.string();
            out->path = path;
            out->frame = frame;
            out->frames = frames;
            out->series = series.value_or("");
            warnHeld();
            if (frames > 1 && !frame)
                warn(path.string() + " has " + std::to_string(frames) +
                     " frames (4D); showing frame 0 (frame=N picks another)");
            return out;
        },
        py::arg("path"), py::arg("frame") = py::none(), py::arg("series") = py::none(),
        py::arg("allow_outside_data") = false, R"doc(
Read a volume: NIfTI-1/2 (.nii, .nii.gz, .hdr), NRRD (.nrrd, .nhdr), MetaImage (.mha, .mhd), a
DICOM file, or a folder holding a DICOM series.

frame: of a 4D file, the frame to load (default 0, with a warning).
series: of a DICOM folder with several series, "N" (from 1, as volclip.info lists them) or a
    SeriesInstanceUID.
allow_outside_data: let a header (NRRD "data file", MetaImage ElementDataFile, an Analyze .img,
    a DICOMDIR) name data outside its own folder; refused by default, without opening it.
    Images larger than set_max_memory() are refused before anything is allocated.

The file is read the way `volclip render --volume` reads it, without the GIL. Raises
FileNotFoundError for a missing path and volclip.Error for a file volclip cannot read (the
command line's one-line message).
)doc");
}

/// volclip.LabelMap: from_array, its grid, ids and table.
void addLabelMap(py::module_& m)
{
    py::class_<PyLabelMap, std::shared_ptr<PyLabelMap>> labels(m, "LabelMap", R"doc(
A label map (segmentation, atlas): one integer id per voxel, 0 the background, up to 65 535,
with an optional label table (names and colours). Make one with load_labels(path) or
LabelMap.from_array(int_array, affine, names, colours).
)doc");
    labels
        .def_static(
            "from_array",
            [](const py::object& object, const py::object& affine, const py::object& names,
               const py::object& colours) {
                const py::array array = arrayArgument(object, "label array");
                const glm::dmat4 worldFromVoxel = affineFrom(affine, "affine");
                io::RawImage raw = rawFromArray(array, worldFromVoxel, "label array", true);
                auto out = std::make_shared<PyLabelMap>();
                {
                    py::gil_scoped_release release;
                    out->map =
                        std::make_shared<io::LabelMap>(io::labelMapFromRaw(raw, "label array"));
                }
                out->name = "label array";
                if (!names.is_none() || !colours.is_none()) {
                    io::LabelTable table;
                    if (!names.is_none()) {
                        if (!py::isinstance<py::dict>(names))
                            throw py::type_error("names: expected a dict {id: name}");
                        for (const auto& [key, value] : names.cast<py::dict>()) {
                            const std::uint16_t id = idKeyFrom(key, out->name, "names");
                            if (!py::isinstance<py::str>(value))
                                throw py::type_error("names: the name of label " +
                                                     std::to_string(id) + " is not a str");
                            table.entries[id].name = value.cast<std::string>();
                        }
                    }
                    if (!colours.is_none()) {
                        if (!py::isinstance<py::dict>(colours))
                            throw py::type_error("colours: expected a dict {id: (r, g, b)}");
                        for (const auto& [key, value] : colours.cast<py::dict>()) {
                            const std::uint16_t id = idKeyFrom(key, out->name, "colours");
                            const glm::vec3 c =
                                colourFrom(value, "colours[" + std::to_string(id) + "]");
                            io::LabelEntry& entry = table.entries[id];
                            entry.colour = glm::u8vec3(glm::round(c * 255.0f));
                            entry.hasColour = true;
                        }
                    }
                    out->table = std::move(table);
                }
                return out;
            },
            py::arg("array"), py::arg("affine"), py::arg("names") = py::none(),
            py::arg("colours") = py::none(), R"doc(
A label map from a numpy integer array.

array: 3D, shape (X, Y, Z), any integer (or bool) dtype, values 0..65535, C or Fortran order.
    Float arrays are refused (volclip.Error): convert whole-number values with
    array.astype(numpy.uint16).
affine: 4x4 voxel -> world matrix, RAS millimetres (nibabel's img.affine).
names: {id: name}, the label table's names (for Clip.labels(["name"]), tags).
colours: {id: (r, g, b) in 0..1 or "#rrggbb"}.

The ids are copied once into volclip's 16-bit form (without the GIL).
)doc")
        .def_property_readonly(
            "ids",
            [](const PyLabelMap& l) {
                std::vector<int> ids;
                for (std::uint16_t id : l.map->distinctLabels()) ids.push_back(id);
                return ids;
            },
            "The distinct non-zero label ids in the map, ascending.")
        .def(
            "volumes",
            [](const PyLabelMap& l) {
                std::vector<io::LabelVolume> volumes;
                {
                    py::gil_scoped_release release;
                    volumes = io::labelVolumes(*l.map);
                }
                py::dict out;
                for (const io::LabelVolume& each : volumes)
                    out[py::int_(each.id)] = each.millilitres;
                return out;
            },
            R"doc(
{id: millilitres} of every label present: its voxel count times the volume of one voxel of
the map's grid (the determinant of the affine's 3x3 part), as `volclip info --volumes` prints it.
)doc")
        .def_property_readonly(
            "names",
            [](const PyLabelMap& l) {
                py::dict names;
                if (l.table)
                    for (const auto& [id, entry] : l.table->entries)
                        if (!entry.name.empty()) names[py::int_(id)] = entry.name;
                return names;
            },
            "{id: name} of the label table (empty without one).")
        .def_property_readonly(
            "colours",
            [](const PyLabelMap& l) {
                py::dict colours;
                if (l.table)
                    for (const auto& [id, entry] : l.table->entries)
                        if (entry.hasColour)
                            colours[py::int_(id)] =
                                py::make_tuple(entry.colour.r / 255.0, entry.colour.g / 255.0,
                                               entry.colour.b / 255.0);
                return colours;
            },
            "{id: (r, g, b) in 0..1} of the label table's colours (empty without them).")
        .def_property_readonly(
            "dims", [](const PyLabelMap& l) { return dimsOf(l.map->grid); },
            "Voxels along each axis, (X, Y, Z).")
        .def_property_readonly(
            "spacing", [](const PyLabelMap& l) { return spacingOf(l.map->grid); },
            "Length in mm of one voxel step along each axis.")
        .def_property_readonly(
            "world_from_voxel",
            [](const PyLabelMap& l) { return matrixArray(l.map->grid.worldFromVoxel); },
            "The 4x4 voxel -> world (RAS mm) matrix, a new numpy array.")
        .def_property_readonly(
            "name", [](const PyLabelMap& l) { return l.name; },
            "The file it was read from, or \"label array\".")
        .def(
            "array",
            [](const PyLabelMap& l) { return volumeArray(l.map->grid.dims, l.map->labels); },
            "The label ids as a new uint16 array of shape (X, Y, Z) (Fortran order).")
        .def("__repr__", [](const PyLabelMap& l) {
            return "<volclip.LabelMap " + dimsText(l.map->grid) + ", " +
                   std::to_string(l.map->distinctLabels().size()) + " labels, from " + l.name + ">";
        });
}

/// load_labels.
void addLoadLabels(py::module_& m)
{
    m.def(
        "load_labels",
        [](const py::object& pathObject, const py::object& tableObject, bool allowOutsideData) {
            const fs::path path = pathFrom(pathObject, "load_labels");
            requireExists(path);
            fs::path tablePath;
            if (!tableObject.is_none()) {
                tablePath = pathFrom(tableObject, "label_table");
                requireExists(tablePath);
            }
            auto out = std::make_shared<PyLabelMap>();
            {
                py::gil_scoped_release release;
                const io::ScopedReadLimits limits(readLimitsFor(allowOutsideData));
                out->map = std::make_shared<io::LabelMap>(io::readLabelMap(path));
                out->table = tablePath.empty() ? io::findLabelTableBeside(path)
                                               : io::readLabelTable(tablePath);
            }
            out->name = path.string();
            out->path = path;
            out->tablePath = tablePath;
            warnHeld();
            return out;
        },
        py::arg("path"), py::arg("label_table") = py::none(), py::arg("allow_outside_data") = false,
        R"doc(
Read a label map: any image load_volume reads with integer values, or a 3D Slicer
segmentation (.seg.nrrd).

label_table: names and colours (mricron .txt/.lut, FreeSurfer LUT, 3D Slicer .ctbl, ITK-SNAP);
    default: the table beside the file (aal.nii.gz -> aal.nii.txt, ...), or a .seg.nrrd's own.
allow_outside_data: as for load_volume.

Raises FileNotFoundError for a missing file, volclip.Error for one volclip cannot read. An image
that does not look like a label map (an MR image given by mistake: many distinct values that
change between most neighbouring voxels, float data) gives a UserWarning saying why.
)doc");
}

} // namespace

void addData(py::module_& m)
{
    addVolume(m);
    addLoadVolume(m);
    addLabelMap(m);
    addLoadLabels(m);
}

void warnHeld()
{
    for (const std::string& message : takeHeldWarnings()) warnUser(PyExc_UserWarning, message);
}

void warnUser(PyObject* category, const std::string& message)
{
    py::object warnAtCaller;
    try {
        warnAtCaller = py::module_::import("volclip._calls").attr("warn");
    } catch (py::error_already_set&) {
        // The extension imported without its package: at the frame that called it.
        if (PyErr_WarnEx(category, oneLine(message).c_str(), 1) < 0) throw py::error_already_set();
        return;
    }
    warnAtCaller(oneLine(message), py::handle(category));
}

} // namespace volclip::python
