#pragma once

// What the parts of the volclip Python module share: the Python-side objects for volumes and
// label maps, array conversion, progress callbacks, the one GL context, and the error types.

#include "volclip/core/Error.h"
#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/Mesh.h"
#include "volclip/core/Message.h"
#include "volclip/io/ReadLimits.h"
#include "volclip/io/RawImage.h"
#include "volclip/io/Volume.h"
#include "volclip/scene/Scene.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace volclip::gl {
class Context;
}

namespace volclip::python {

namespace py = pybind11;
namespace fs = std::filesystem;

/// A file that is not there: becomes FileNotFoundError (errno ENOENT, the path as filename).
class FileMissing : public std::runtime_error {
public:
    explicit FileMissing(const fs::path& path)
        : std::runtime_error(path.string() + ": no such file or directory"), path_(path)
    {
    }
    const fs::path& path() const { return path_; }

private:
    fs::path path_;
};

/// The process's read limits, with data outside a header's folder allowed when
/// `allowOutsideData` (a call's allow_outside_data=True) or already allowed.
inline io::ReadLimits readLimitsFor(bool allowOutsideData)
{
    io::ReadLimits limits = io::readLimits();
    limits.allowOutsideData = limits.allowOutsideData || allowOutsideData;
    return limits;
}

/// The warnings the libraries held (volclip::warn: a NIfTI transform that is not finite, files
/// a DICOM scan could not read, ...), issued as UserWarning; with the GIL, after a call's work.
/// The module holds them at import so that they come this way, not as raw stderr.
void warnHeld();

/// Issue a warning (with the GIL) at the user's call: the first frame outside the volclip
/// package, whose entry points call the extension.
void warnUser(PyObject* category, const std::string& message);

/// Throw FileMissing unless `path` exists (a file or a folder).
void requireExists(const fs::path& path);

/// A path from a Python str or os.PathLike; TypeError otherwise.
fs::path pathFrom(const py::handle& object, const char* what);
bool isPathLike(const py::handle& object);

/// volclip.Volume: a volume in volclip's stored form, shared with the scenes that show it.
struct PyVolume {
    std::shared_ptr<const io::Volume> volume;
    std::string name; ///< the file, or "array"
    fs::path path;    ///< the file it was read from; empty for an array
    std::optional<int> frame;
    int frames = 1; ///< in its file: an overlay of a 4D file names its frame
    std::string series;
};

/// volclip.LabelMap: a label map and its table.
struct PyLabelMap {
    std::shared_ptr<const io::LabelMap> map;
    std::optional<io::LabelTable> table;
    std::string name;   ///< the file, or "label array"
    fs::path path;      ///< empty for an array
    fs::path tablePath; ///< the label_table given to load_labels, if any

    /// The table to look label names up in; null without one.
    const io::LabelTable* tableOrNull() const { return table ? &*table : nullptr; }
};

// ---------------------------------------------------------------------------------------------
// Arrays (Arrays.cpp)

/// "(2, 3)": a shape as Python prints it.
std::string shapeText(const py::array& array);
/// A 4x4 voxel -> world matrix from anything numpy takes; Error when not 4x4, not finite, not
/// affine (last row 0 0 0 1) or singular.
glm::dmat4 affineFrom(const py::handle& object, const std::string& what);
py::array_t<double> matrixArray(const glm::dmat4& matrix);
/// A 3-vector (any sequence of 3 finite numbers); Error otherwise.
glm::dvec3 vectorFrom(const py::handle& object, const std::string& what);
/// The readers' voxel cap (io's kMaxVoxels), for arrays too.
inline constexpr std::uint64_t kMaxVoxelsFromArray = std::uint64_t(1) << 31;
/// Error "WHAT: needs N GiB, more than ..." when `bytes` exceed io::memoryLimitBytes().
void requireMemory(std::uint64_t bytes, const std::string& what);
/// A 3D numeric array as a raw image (x fastest) on a grid of that affine; the one copy is made
/// with the GIL released. Error for other shapes, empty axes; TypeError for non-numeric dtypes.
io::RawImage rawFromArray(const py::array& array, const glm::dmat4& worldFromVoxel,
                          const std::string& what, bool labels);
/// A new (X, Y, Z) Fortran-ordered array of `values` laid out x fastest.
template <class T>
py::array_t<T> volumeArray(const glm::ivec3& dims, const std::vector<T>& values);
/// A colour (r, g, b) in 0..1 or "#rrggbb".
glm::vec3 colourFrom(const py::handle& object, const std::string& what);
/// Vertices (N, 3) and faces (M, 3) as a mesh; Error for bad shapes, indices or values.
io::Mesh meshFromArrays(const py::handle& vertices, const py::handle& faces);
/// (vertices float64 (N, 3), faces int32 (M, 3)).
py::tuple meshArrays(const io::Mesh& mesh);

// ---------------------------------------------------------------------------------------------
// Progress

/// Python's signal handlers (Ctrl-C's KeyboardInterrupt) for work running without the GIL:
/// raised() takes the GIL and runs the handlers of the signals that arrived; an exception one
/// raises is kept, and raised again by rethrowIfRaised() once the GIL is back.
class SignalCheck {
public:
    /// Without the GIL: whether a handler raised, now or at an earlier check.
    bool raised();
    /// With the GIL: raise the handler's exception, if one raised.
    void rethrowIfRaised();

private:
    std::unique_ptr<py::error_already_set> error_;
};

/// A Python progress callback for a build running without the GIL: each report takes the GIL,
/// runs the handlers of signals that arrived (Ctrl-C) and calls the callback, if any; an
/// exception either raises cancels the build (scene::Cancelled) and is raised again by
/// rethrowIfFailed() once the GIL is back.
class ProgressBridge {
public:
    explicit ProgressBridge(py::object callback);
    ~ProgressBridge();
    scene::Progress progress();
    /// Report a stage from code without the GIL (throws scene::Cancelled after a failure).
    void report(std::string_view stage, double fraction);
    /// With the GIL: raise the callback's exception, if it raised one.
    void rethrowIfFailed();

private:
    py::object callback_;
    std::atomic<bool> cancel_{false};
    std::unique_ptr<py::error_already_set> error_;
};

// ---------------------------------------------------------------------------------------------
// GL (Gl.cpp)

/// Holds the module's one headless context current on this thread, with the GL mutex: renders
/// from several threads take turns. The context is made on first use and lives as long as the
/// process. Construct only without the GIL.
class GlLock {
public:
    GlLock();
    ~GlLock();
    GlLock(const GlLock&) = delete;
    GlLock& operator=(const GlLock&) = delete;
    gl::Context& context() { return *context_; }

private:
    std::unique_lock<std::mutex> lock_;
    gl::Context* context_ = nullptr;
};

// ---------------------------------------------------------------------------------------------
// Registration

void addData(py::module_& m);    ///< Volume, LabelMap, load_volume, load_labels (Data.cpp)
void addClip(py::module_& m);    ///< Clip (ClipBindings.cpp)
void addTags(py::module_& m);    ///< Tags (TagsBindings.cpp)
void addFade(py::module_& m);    ///< Fade (TagsBindings.cpp)
void addScene(py::module_& m);   ///< Scene (SceneBindings.cpp, PyScene.cpp)
void addOverlay(py::module_& m); ///< Overlay (OverlayBindings.cpp)

/// A volume as a Python Volume object.
std::shared_ptr<PyVolume> wrapVolume(std::shared_ptr<const io::Volume> volume, std::string name);
/// Labels chosen in Python: ids (ints) and names (strs), or "all".
struct LabelChoice {
    std::vector<std::uint16_t> ids;
    std::vector<std::string> names;
    bool all = false;
    bool empty() const { return ids.empty() && names.empty() && !all; }
};
/// An int, a str, or a sequence of them (or "all" when `allowAll`); Error/TypeError otherwise.
LabelChoice labelChoiceFrom(const py::handle& object, const std::string& what, bool allowAll);
/// The ids, sorted and unique, names looked up in `table` (null: there is none; Error naming
/// `what` when there is no table or a name is not in it). "all" gives an empty list.
std::vector<std::uint16_t> resolveLabels(const LabelChoice& choice, const io::LabelTable* table,
                                         const std::string& labelsName, const std::string& what);
/// Error "WHAT: label 999 not present in NAME (its 116 labels: 1-116; ...)" unless every id
/// occurs in the map: the hint gives the ids present as ranges, and for an id among them the
/// nearest present ids with their names.
void requireLabelsPresent(const std::vector<std::uint16_t>& ids, const PyLabelMap& labels,
                          const std::string& what);
/// One label id from a Python key (an int 1..65535, or a name through the table, null: none).
std::uint16_t labelIdFrom(const py::handle& key, const io::LabelTable* table,
                          const std::string& labelsName, const std::string& what);

} // namespace volclip::python
