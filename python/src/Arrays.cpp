// numpy in and out: volumes and label maps, matrices, vectors, colours, meshes; label choices;
// progress callbacks.

#include "Bindings.h"

#include "volclip/scene/LabelSelection.h"

#include "volclip/core/ParallelFor.h"
#include "volclip/scene/Text.h"
#include "volclip/segmentation/LabelSelection.h"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>

namespace volclip::python {

void requireExists(const fs::path& path)
{
    std::error_code error;
    if (path.empty() || !fs::exists(path, error)) throw FileMissing(path);
}

bool isPathLike(const py::handle& object)
{
    return py::isinstance<py::str>(object) || py::hasattr(object, "__fspath__");
}

fs::path pathFrom(const py::handle& object, const char* what)
{
    if (py::isinstance<py::str>(object)) return fs::path(object.cast<std::string>());
    if (py::hasattr(object, "__fspath__")) {
        const py::object path = object.attr("__fspath__")();
        if (py::isinstance<py::str>(path)) return fs::path(path.cast<std::string>());
    }
    throw py::type_error(std::string(what) + ": expected a path (str or os.PathLike), got " +
                         py::str(py::type::handle_of(object).attr("__name__")).cast<std::string>());
}

std::string shapeText(const py::array& array)
{
    std::string text = "(";
    for (py::ssize_t i = 0; i < array.ndim(); ++i) {
        if (i) text += ", ";
        text += std::to_string(array.shape(i));
    }
    if (array.ndim() == 1) text += ",";
    return text + ")";
}

namespace {

/// A numeric array of doubles (any dtype numpy casts), or TypeError naming `what`.
py::array_t<double, py::array::c_style | py::array::forcecast>
doubles(const py::handle& object, const std::string& what, const char* expected)
{
    if (py::isinstance<py::str>(object) || object.is_none())
        throw py::type_error(what + ": expected " + expected);
    try {
        return py::array_t<double, py::array::c_style | py::array::forcecast>(
            py::reinterpret_borrow<py::object>(object));
    } catch (const py::error_already_set&) {
        throw py::type_error(what + ": expected " + expected);
    }
}

template <class T>
T load(const std::uint8_t* p)
{
    T value;
    std::memcpy(&value, p, sizeof(T));
    return value;
}

/// Copy a strided 3D array (`Src` elements) into `out` x fastest, converting to `Dst`. Tiles
/// when z varies fastest in memory (a C-ordered (X, Y, Z) array), so both sides stay in cache.
template <class Src, class Dst>
void copyXFastest(const std::uint8_t* base, const py::ssize_t stride[3], glm::ivec3 d, Dst* out)
{
    const std::size_t nx = std::size_t(d.x), ny = std::size_t(d.y);
    if (std::abs(stride[0]) <= std::abs(stride[2])) {
        parallelForChunks(d.z, 4, [&](int k0, int k1) {
            for (int k = k0; k < k1; ++k)
                for (int j = 0; j < d.y; ++j) {
                    const std::uint8_t* row = base + k * stride[2] + j * stride[1];
                    Dst* o = out + (std::size_t(k) * ny + std::size_t(j)) * nx;
                    for (int i = 0; i < d.x; ++i) o[i] = Dst(load<Src>(row + i * stride[0]));
                }
        });
        return;
    }
    constexpr int kTile = 64;
    parallelForChunks(d.y, 4, [&](int j0, int j1) {
        for (int j = j0; j < j1; ++j)
            for (int k0 = 0; k0 < d.z; k0 += kTile) {
                const int k1 = std::min(d.z, k0 + kTile);
                for (int i0 = 0; i0 < d.x; i0 += kTile) {
                    const int i1 = std::min(d.x, i0 + kTile);
                    for (int i = i0; i < i1; ++i) {
                        const std::uint8_t* p = base + i * stride[0] + j * stride[1];
                        Dst* o = out + std::size_t(j) * nx + std::size_t(i);
                        for (int k = k0; k < k1; ++k)
                            o[std::size_t(k) * ny * nx] = Dst(load<Src>(p + k * stride[2]));
                    }
                }
            }
    });
}

/// Smallest and largest value of a strided 3D array of 64-bit integers.
template <class T>
std::pair<T, T> rangeOf(const std::uint8_t* base, const py::ssize_t stride[3], glm::ivec3 d)
{
    T lo = std::numeric_limits<T>::max(), hi = std::numeric_limits<T>::lowest();
    for (int k = 0; k < d.z; ++k)
        for (int j = 0; j < d.y; ++j)
            for (int i = 0; i < d.x; ++i) {
                const T v = load<T>(base + i * stride[0] + j * stride[1] + k * stride[2]);
                lo = std::min(lo, v);
                hi = std::max(hi, v);
            }
    return {lo, hi};
}

template <class Src>
void fill(io::RawImage& raw, io::ScalarType type, const std::uint8_t* base,
          const py::ssize_t stride[3], glm::ivec3 d)
{
    raw.type = type;
    const std::size_t count = raw.grid.voxelCount();
    raw.bytes.resize(count * io::scalarTypeSize(type));
    auto run = [&](auto tag) {
        using Dst = decltype(tag);
        copyXFastest<Src, Dst>(base, stride, d, reinterpret_cast<Dst*>(raw.bytes.data()));
    };
    switch (type) {
    case io::ScalarType::UInt8: run(std::uint8_t{}); break;
    case io::ScalarType::Int8: run(std::int8_t{}); break;
    case io::ScalarType::UInt16: run(std::uint16_t{}); break;
    case io::ScalarType::Int16: run(std::int16_t{}); break;
    case io::ScalarType::UInt32: run(std::uint32_t{}); break;
    case io::ScalarType::Int32: run(std::int32_t{}); break;
    case io::ScalarType::Float32: run(float{}); break;
    case io::ScalarType::Float64: run(double{}); break;
    }
}

} // namespace

void requireMemory(std::uint64_t bytes, const std::string& what)
{
    // Linux hands out more memory than it has and kills the process later: ask first.
    const std::uint64_t limit = io::memoryLimitBytes();
    if (bytes <= limit) return;
    const double gib = 1024.0 * 1024.0 * 1024.0;
    char text[160];
    std::snprintf(text, sizeof text,
                  ": needs %.1f GiB, more than the %.1f GiB of memory this process may use",
                  double(bytes) / gib, double(limit) / gib);
    throw Error(what + text);
}

io::RawImage rawFromArray(const py::array& given, const glm::dmat4& worldFromVoxel,
                          const std::string& what, bool labels)
{
    py::array array = given;
    if (array.ndim() != 3)
        throw Error(what + ": expected a 3D array (X, Y, Z), got shape " + shapeText(array) +
                    (array.ndim() == 4 ? " (take one frame of a 4D array: array[..., t])" : ""));
    for (int a = 0; a < 3; ++a) {
        if (array.shape(a) == 0)
            throw Error(what + ": the array of shape " + shapeText(array) +
                        " is empty: every axis needs at least one voxel");
        if (array.shape(a) > 65536)
            throw Error(what + ": the array of shape " + shapeText(array) +
                        " has more than 65536 voxels along an axis");
    }
    py::dtype dtype = array.dtype();
    const char kind = dtype.kind();
    const py::ssize_t size = dtype.itemsize();
    const std::string dtypeName = py::str(dtype).cast<std::string>();
    if (kind != 'b' && kind != 'u' && kind != 'i' && kind != 'f')
        throw py::type_error(what + ": expected an array of numbers, got dtype " + dtypeName);
    if (labels && kind == 'f')
        throw Error(what + ": expected an integer array of label ids, got dtype " + dtypeName +
                    " (convert whole-number values with array.astype(numpy.uint16))");
    // The readers' caps, checked before anything is allocated: at most kMaxVoxelsFromArray
    // voxels, and the copies made here (a RawImage of the array's type, converted first for the
    // dtypes numpy converts, then the 16-bit stored form) within this process's memory.
    const std::uint64_t voxels = std::uint64_t(array.shape(0)) * std::uint64_t(array.shape(1)) *
                                 std::uint64_t(array.shape(2));
    if (voxels > kMaxVoxelsFromArray)
        throw Error(what + ": the array of shape " + shapeText(array) + " has " +
                    std::to_string(voxels) + " voxels, more than volclip reads (" +
                    std::to_string(kMaxVoxelsFromArray) + ")");
    // Half floats, long doubles and byte-swapped data: numpy converts them first (a second copy).
    const bool native = dtype.attr("isnative").cast<bool>();
    const bool converted = !native || (kind == 'f' && size != 4 && size != 8);
    const std::uint64_t rawBytes = std::uint64_t(std::max<py::ssize_t>(size, 4));
    requireMemory(voxels * ((converted ? 2 * rawBytes : rawBytes) + 2), what);
    if (converted) {
        const py::object target = kind == 'f' ? py::str(size <= 4 ? "float32" : "float64")
                                              : dtype.attr("newbyteorder")("=");
        array = array.attr("astype")(target);
        dtype = array.dtype();
    }

    io::RawImage raw;
    raw.format = io::ImageFormat::Nifti1;
    raw.grid.dims = glm::ivec3(int(array.shape(0)), int(array.shape(1)), int(array.shape(2)));
    raw.grid.worldFromVoxel = worldFromVoxel;
    raw.geometrySource = "affine";
    const py::ssize_t stride[3] = {array.strides(0), array.strides(1), array.strides(2)};
    const auto* base = static_cast<const std::uint8_t*>(array.data());
    const glm::ivec3 d = raw.grid.dims;
    const char k = dtype.kind();
    const py::ssize_t s = dtype.itemsize();

    std::string problem;
    {
        py::gil_scoped_release release;
        if (k == 'b' || (k == 'u' && s == 1)) {
            fill<std::uint8_t>(raw, io::ScalarType::UInt8, base, stride, d);
        } else if (k == 'i' && s == 1) {
            fill<std::int8_t>(raw, io::ScalarType::Int8, base, stride, d);
        } else if (k == 'u' && s == 2) {
            fill<std::uint16_t>(raw, io::ScalarType::UInt16, base, stride, d);
        } else if (k == 'i' && s == 2) {
            fill<std::int16_t>(raw, io::ScalarType::Int16, base, stride, d);
        } else if (k == 'u' && s == 4) {
            fill<std::uint32_t>(raw, io::ScalarType::UInt32, base, stride, d);
        } else if (k == 'i' && s == 4) {
            fill<std::int32_t>(raw, io::ScalarType::Int32, base, stride, d);
        } else if (k == 'f' && s == 4) {
            fill<float>(raw, io::ScalarType::Float32, base, stride, d);
        } else if (k == 'f' && s == 8) {
            fill<double>(raw, io::ScalarType::Float64, base, stride, d);
        } else if (k == 'i' && s == 8) {
            // 64-bit integers (numpy's default): exact as 32-bit when they fit, else doubles.
            const auto [lo, hi] = rangeOf<std::int64_t>(base, stride, d);
            if (labels && (lo < 0 || hi > 65535))
                problem = "label ids must be 0..65535, found " + std::to_string(lo) + ".." +
                          std::to_string(hi);
            else if (lo >= std::numeric_limits<std::int32_t>::min() &&
                     hi <= std::numeric_limits<std::int32_t>::max())
                fill<std::int64_t>(raw, io::ScalarType::Int32, base, stride, d);
            else
                fill<std::int64_t>(raw, io::ScalarType::Float64, base, stride, d);
        } else if (k == 'u' && s == 8) {
            const auto [lo, hi] = rangeOf<std::uint64_t>(base, stride, d);
            (void)lo;
            if (labels && hi > 65535)
                problem = "label ids must be 0..65535, found values up to " + std::to_string(hi);
            else if (hi <= std::numeric_limits<std::uint32_t>::max())
                fill<std::uint64_t>(raw, io::ScalarType::UInt32, base, stride, d);
            else
                fill<std::uint64_t>(raw, io::ScalarType::Float64, base, stride, d);
        } else {
            problem = "unsupported dtype " + dtypeName;
        }
    }
    if (!problem.empty()) throw Error(what + ": " + problem);
    return raw;
}

template <class T>
py::array_t<T> volumeArray(const glm::ivec3& dims, const std::vector<T>& values)
{
    py::array_t<T, py::array::f_style> out(
        {py::ssize_t(dims.x), py::ssize_t(dims.y), py::ssize_t(dims.z)});
    std::memcpy(out.mutable_data(), values.data(), values.size() * sizeof(T));
    return out;
}
template py::array_t<float> volumeArray(const glm::ivec3&, const std::vector<float>&);
template py::array_t<std::uint16_t> volumeArray(const glm::ivec3&,
                                                const std::vector<std::uint16_t>&);
template py::array_t<std::uint8_t> volumeArray(const glm::ivec3&, const std::vector<std::uint8_t>&);

glm::dmat4 affineFrom(const py::handle& object, const std::string& what)
{
    const auto a = doubles(object, what, "a 4x4 matrix (voxel -> world mm)");
    if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
        throw Error(what + ": expected a 4x4 matrix, got shape " + shapeText(a));
    glm::dmat4 m(1.0);
    for (int row = 0; row < 4; ++row)
        for (int column = 0; column < 4; ++column) {
            const double v = a.at(row, column);
            if (!std::isfinite(v))
                throw Error(what + ": the matrix holds NaN or Inf (row " + std::to_string(row) +
                            ", column " + std::to_string(column) + ")");
            m[column][row] = v;
        }
    if (std::abs(m[0][3]) > 1e-9 || std::abs(m[1][3]) > 1e-9 || std::abs(m[2][3]) > 1e-9 ||
        std::abs(m[3][3] - 1.0) > 1e-9)
        throw Error(what + ": not an affine matrix: its last row must be 0, 0, 0, 1");
    m[0][3] = m[1][3] = m[2][3] = 0.0;
    m[3][3] = 1.0;
    const glm::dmat3 axes(m);
    const double scale = glm::length(axes[0]) * glm::length(axes[1]) * glm::length(axes[2]);
    if (!(scale > 0.0) || std::abs(glm::determinant(axes)) <= 1e-9 * scale)
        throw Error(what + ": the affine is singular (its 3x3 part has determinant 0): a voxel "
                           "grid needs three independent axes");
    return m;
}

py::array_t<double> matrixArray(const glm::dmat4& m)
{
    py::array_t<double> out({4, 4});
    auto view = out.mutable_unchecked<2>();
    for (int row = 0; row < 4; ++row)
        for (int column = 0; column < 4; ++column) view(row, column) = m[column][row] + 0.0;
    return out;
}

glm::dvec3 vectorFrom(const py::handle& object, const std::string& what)
{
    const auto a = doubles(object, what, "3 numbers (x, y, z)");
    if (a.size() != 3)
        throw Error(what + ": expected 3 numbers (x, y, z), got shape " + shapeText(a));
    const double* p = a.data();
    for (int i = 0; i < 3; ++i)
        if (!std::isfinite(p[i])) throw Error(what + ": NaN or Inf");
    return {p[0], p[1], p[2]};
}

glm::vec3 colourFrom(const py::handle& object, const std::string& what)
{
    if (py::isinstance<py::str>(object))
        return scene::parseColour(object.cast<std::string>(), what);
    const auto a = doubles(object, what, "a colour (r, g, b) in 0..1 or \"#rrggbb\"");
    if (a.size() != 3)
        throw Error(what + ": expected a colour (r, g, b) in 0..1 or \"#rrggbb\", got shape " +
                    shapeText(a));
    const double* p = a.data();
    for (int i = 0; i < 3; ++i)
        if (!(p[i] >= 0.0 && p[i] <= 1.0))
            throw Error(what + ": colour components are 0..1, got " +
                        scene::formatNumbers({p[0], p[1], p[2]}));
    return {float(p[0]), float(p[1]), float(p[2])};
}

io::Mesh meshFromArrays(const py::handle& verticesObject, const py::handle& facesObject)
{
    const auto vertices = doubles(verticesObject, "mesh vertices", "an (N, 3) array");
    if (vertices.ndim() != 2 || vertices.shape(1) != 3)
        throw Error("mesh vertices: expected an (N, 3) array, got shape " + shapeText(vertices));
    const py::array facesArray = py::array::ensure(facesObject);
    if (!facesArray) {
        PyErr_Clear();
        throw py::type_error("mesh faces: expected an (M, 3) array of vertex indices");
    }
    const char kind = facesArray.dtype().kind();
    if (kind != 'i' && kind != 'u')
        throw py::type_error("mesh faces: expected integer vertex indices, got dtype " +
                             py::str(facesArray.dtype()).cast<std::string>());
    const auto faces =
        py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>(facesArray);
    if (faces.ndim() != 2 || faces.shape(1) != 3)
        throw Error("mesh faces: expected an (M, 3) array, got shape " + shapeText(faces));
    if (faces.shape(0) == 0) throw Error("mesh faces: the mesh has no triangles");
    io::Mesh mesh;
    const py::ssize_t n = vertices.shape(0);
    mesh.positions.reserve(std::size_t(n));
    const double* v = vertices.data();
    for (py::ssize_t i = 0; i < n; ++i) {
        if (!std::isfinite(v[3 * i]) || !std::isfinite(v[3 * i + 1]) ||
            !std::isfinite(v[3 * i + 2]))
            throw Error("mesh vertices: vertex " + std::to_string(i) + " is NaN or Inf");
        mesh.positions.emplace_back(float(v[3 * i]), float(v[3 * i + 1]), float(v[3 * i + 2]));
    }
    const std::int64_t* f = faces.data();
    mesh.triangles.reserve(std::size_t(faces.shape(0)));
    for (py::ssize_t t = 0; t < faces.shape(0); ++t) {
        glm::uvec3 triangle;
        for (int c = 0; c < 3; ++c) {
            const std::int64_t index = f[3 * t + c];
            if (index < 0 || index >= n)
                throw Error("mesh faces: face " + std::to_string(t) + " names vertex " +
                            std::to_string(index) + ", not one of the " + std::to_string(n) +
                            " vertices");
            triangle[c] = unsigned(index);
        }
        mesh.triangles.push_back(triangle);
    }
    return mesh;
}

py::tuple meshArrays(const io::Mesh& mesh)
{
    py::array_t<double> vertices({py::ssize_t(mesh.positions.size()), py::ssize_t(3)});
    double* v = vertices.mutable_data();
    for (std::size_t i = 0; i < mesh.positions.size(); ++i)
        for (int c = 0; c < 3; ++c) v[3 * i + c] = mesh.positions[i][c];
    py::array_t<std::int32_t> faces({py::ssize_t(mesh.triangles.size()), py::ssize_t(3)});
    std::int32_t* f = faces.mutable_data();
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
        for (int c = 0; c < 3; ++c) f[3 * t + c] = std::int32_t(mesh.triangles[t][c]);
    return py::make_tuple(vertices, faces);
}

// ---------------------------------------------------------------------------------------------
// Labels

namespace {

void addLabelItem(const py::handle& item, LabelChoice& choice, const std::string& what,
                  bool allowAll)
{
    if (py::isinstance<py::str>(item)) {
        const std::string text = item.cast<std::string>();
        if (allowAll && text == "all")
            choice.all = true;
        else if (text.empty())
            throw Error(what + ": an empty label name");
        else
            choice.names.push_back(text);
        return;
    }
    if (PyIndex_Check(item.ptr()) && !PyBool_Check(item.ptr())) {
        const py::object index = py::reinterpret_steal<py::object>(PyNumber_Index(item.ptr()));
        if (!index) throw py::error_already_set();
        int overflow = 0;
        const long long id = PyLong_AsLongLongAndOverflow(index.ptr(), &overflow);
        if (overflow)
            throw Error(what + ": label " + std::string(py::str(index)) + " is not an id 1..65535");
        if (id < 1 || id > 65535)
            throw Error(what + ": label " + std::to_string(id) +
                        (id == 0 ? " is the background" : " is not an id 1..65535"));
        choice.ids.push_back(std::uint16_t(id));
        return;
    }
    throw py::type_error(what + ": expected label ids (int) or names (str), got " +
                         py::str(py::type::handle_of(item).attr("__name__")).cast<std::string>());
}

} // namespace

LabelChoice labelChoiceFrom(const py::handle& object, const std::string& what, bool allowAll)
{
    LabelChoice choice;
    if (object.is_none()) return choice;
    if (py::isinstance<py::str>(object) || PyIndex_Check(object.ptr())) {
        addLabelItem(object, choice, what, allowAll);
        return choice;
    }
    if (!py::isinstance<py::iterable>(object))
        throw py::type_error(what + ": expected label ids (int) or names (str), or a list of them");
    for (const py::handle item : object) addLabelItem(item, choice, what, false);
    return choice;
}

std::vector<std::uint16_t> resolveLabels(const LabelChoice& choice, const io::LabelTable* table,
                                         const std::string& labelsName, const std::string& what)
{
    // A str may list several names ("Hippocampus_L, Hippocampus_R"), as a flag does.
    scene::LabelSelection selection{choice.ids, {}};
    for (const std::string& text : choice.names) {
        const scene::LabelSelection part = scene::parseLabelNames(text, what);
        selection.names.insert(selection.names.end(), part.names.begin(), part.names.end());
    }
    return scene::resolveLabels(selection, table, what, labelsName);
}

std::uint16_t labelIdFrom(const py::handle& key, const io::LabelTable* table,
                          const std::string& labelsName, const std::string& what)
{
    LabelChoice choice;
    addLabelItem(key, choice, what, false);
    const std::vector<std::uint16_t> ids = resolveLabels(choice, table, labelsName, what);
    return ids.front();
}

void requireLabelsPresent(const std::vector<std::uint16_t>& ids, const PyLabelMap& labels,
                          const std::string& what)
{
    if (ids.empty()) throw Error(what + ": the label selection is empty");
    std::vector<std::uint16_t> present;
    {
        py::gil_scoped_release release;
        present = labels.map->distinctLabels();
    }
    std::vector<std::uint16_t> absent;
    for (std::uint16_t id : ids)
        if (!std::binary_search(present.begin(), present.end(), id)) absent.push_back(id);
    if (absent.empty()) return;
    const io::LabelTable* table = labels.tableOrNull();
    const auto named = [&](std::uint16_t id) {
        std::string text = std::to_string(id);
        if (table) {
            const auto entry = table->entries.find(id);
            if (entry != table->entries.end() && !entry->second.name.empty())
                text += " " + entry->second.name;
        }
        return text;
    };
    std::string hint;
    if (present.empty()) {
        hint = "it has no labels";
    } else {
        std::string ranges = segmentation::formatLabelIds(present);
        if (ranges.size() > 80) ranges = ranges.substr(0, ranges.rfind(',', 80)) + ",...";
        hint = "its " + std::to_string(present.size()) + " labels: " + ranges;
        // Beside an id among the present ones, its neighbours by id, with their names; past
        // the ends, the ranges say it all.
        const std::uint16_t first = absent.front();
        if (first > present.front() && first < present.back()) {
            const auto above = std::upper_bound(present.begin(), present.end(), first);
            hint += "; nearest: " + named(*(above - 1)) + ", " + named(*above);
        }
        if (table && absent.size() == 1) {
            const auto entry = table->entries.find(first);
            if (entry != table->entries.end() && !entry->second.name.empty())
                hint += "; the label table names " + std::to_string(first) + " " +
                        entry->second.name + ", but no voxel has it";
        }
    }
    throw Error(what + ": label " + segmentation::formatLabelIds(absent) + " not present in " +
                labels.name + " (" + hint + ")");
}

// ---------------------------------------------------------------------------------------------
// Progress

bool SignalCheck::raised()
{
    if (error_) return true;
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() == 0) return false;
    error_ = std::make_unique<py::error_already_set>();
    return true;
}

void SignalCheck::rethrowIfRaised()
{
    if (error_) {
        py::error_already_set error = std::move(*error_);
        error_.reset();
        throw error;
    }
}

ProgressBridge::ProgressBridge(py::object callback) : callback_(std::move(callback))
{
    if (!callback_.is_none() && !PyCallable_Check(callback_.ptr()))
        throw py::type_error("progress: expected a callable progress(stage, fraction)");
}

ProgressBridge::~ProgressBridge() = default;

void ProgressBridge::report(std::string_view stage, double fraction)
{
    if (cancel_.load()) throw scene::Cancelled();
    py::gil_scoped_acquire gil;
    try {
        // Ctrl-C stops the build at its next report, with or without a callback.
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        if (!callback_.is_none()) callback_(std::string(stage), fraction);
    } catch (py::error_already_set& e) {
        error_ = std::make_unique<py::error_already_set>(std::move(e));
        cancel_.store(true);
        throw scene::Cancelled();
    }
}

scene::Progress ProgressBridge::progress()
{
    scene::Progress progress;
    progress.cancel = &cancel_;
    progress.report = [this](std::string_view stage, double fraction) { report(stage, fraction); };
    return progress;
}

void ProgressBridge::rethrowIfFailed()
{
    if (error_) {
        py::error_already_set error = std::move(*error_);
        error_.reset();
        throw error;
    }
}

} // namespace volclip::python
