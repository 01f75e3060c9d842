#include "volclip/io/Mesh.h"

#include "MeshReaders.h"
#include "ReaderSupport.h"

#include "volclip/io/QuietOpenMesh.h"
#include "volclip/io/AtomicFile.h"
#include "volclip/core/Error.h"

// OpenMesh registers its readers and writers only when MeshIO.hh is seen before the kernel.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <algorithm>
#include <cctype>
#include <string>
#include <system_error>

namespace fs = std::filesystem;

namespace volclip::io {

namespace {

using OmMesh = OpenMesh::TriMesh_ArrayKernelT<>;

enum class MeshFormat { Stl, Obj, Ply, Off, Gifti, FreeSurfer };

/// Enough digits that a float survives the text formats (OBJ, OFF) bit for bit.
constexpr std::streamsize kTextPrecision = 9;

[[noreturn]] void fail(const fs::path& path, const std::string& problem)
{
    throw Error(path.string() + ": " + problem);
}

std::string lowerExtension(const fs::path& path)
{
    std::string extension = path.extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return extension;
}

MeshFormat formatOf(const fs::path& path, bool reading)
{
    const std::string extension = lowerExtension(path);
    if (extension == ".stl") return MeshFormat::Stl;
    if (extension == ".obj") return MeshFormat::Obj;
    if (extension == ".ply") return MeshFormat::Ply;
    if (extension == ".off") return MeshFormat::Off;
    if (reading && extension == ".gii") return MeshFormat::Gifti;
    if (!reading)
        fail(path, "unknown mesh format '" + path.extension().string() +
                       "' (expected .stl, .obj, .ply or .off)");
    fail(path, "unknown mesh format '" + path.extension().string() +
                   "' (expected .stl, .obj, .ply, .off, .gii or a FreeSurfer surface)");
}

OmMesh toOpenMesh(const Mesh& mesh)
{
    OmMesh om;
    om.reserve(mesh.positions.size(), 3 * mesh.triangles.size(), mesh.triangles.size());
    for (const glm::vec3& p : mesh.positions) om.add_vertex(OmMesh::Point(p.x, p.y, p.z));
    for (const glm::uvec3& t : mesh.triangles) {
        VOLCLIP_CHECK(t.x < mesh.positions.size() && t.y < mesh.positions.size() &&
                      t.z < mesh.positions.size());
        const OmMesh::VertexHandle v[3] = {OmMesh::VertexHandle(int(t.x)),
                                           OmMesh::VertexHandle(int(t.y)),
                                           OmMesh::VertexHandle(int(t.z))};
        if (om.add_face(v[0], v[1], v[2]).is_valid()) continue;
        // A halfedge mesh cannot hold a non-manifold or degenerate triangle; writing it with
        // vertices of its own keeps every triangle in the file, as OpenMesh's readers do.
        OmMesh::VertexHandle copy[3];
        for (int i = 0; i < 3; ++i) {
            // By value: add_vertex may grow the array that point() refers into.
            const OmMesh::Point p = om.point(v[i]);
            copy[i] = om.add_vertex(p);
        }
        om.add_face(copy[0], copy[1], copy[2]);
    }
    return om;
}

Mesh fromOpenMesh(const OmMesh& om)
{
    Mesh mesh;
    mesh.positions.reserve(om.n_vertices());
    for (const auto vh : om.vertices()) {
        const OmMesh::Point& p = om.point(vh);
        mesh.positions.emplace_back(p[0], p[1], p[2]);
    }
    mesh.triangles.reserve(om.n_faces());
    for (const auto fh : om.faces()) {
        glm::uvec3 triangle{0};
        int corner = 0;
        for (const auto vh : om.fv_range(fh)) {
            if (corner < 3) triangle[corner] = unsigned(vh.idx());
            ++corner;
        }
        if (corner == 3) mesh.triangles.push_back(triangle);
    }
    return mesh;
}

void writeColoured(const Mesh& mesh, const fs::path& path, MeshFormat format)
{
    if (format != MeshFormat::Obj) {
        writeAtomically(path, [&](const fs::path& temporary) {
            if (format == MeshFormat::Ply) detail::writeColouredPly(mesh, path, temporary);
            if (format == MeshFormat::Stl) detail::writeColouredStl(mesh, path, temporary);
            if (format == MeshFormat::Off) detail::writeColouredOff(mesh, path, temporary);
        });
        return;
    }
    const fs::path mtl = objMaterialsPath(path);
    writeAtomicallyTogether({mtl, path}, [&](const std::vector<fs::path>& temporaries) {
        detail::writeObjMaterials(mesh, mtl, temporaries[0]);
        detail::writeColouredObj(mesh, path, temporaries[1], mtl.filename().string());
    });
}

} // namespace

fs::path objMaterialsPath(const fs::path& objPath)
{
    // `mtllib` takes file names separated by blanks: the .mtl's name has none.
    std::string name = fs::path(objPath).replace_extension(".mtl").filename().string();
    for (char& c : name)
        if (std::isspace(static_cast<unsigned char>(c))) c = '_';
    return objPath.parent_path() / name;
}

glm::dvec3 freeSurferCentreRas(const Grid& grid)
{
    return glm::dvec3(grid.worldFromVoxel * glm::dvec4(0.5 * glm::dvec3(grid.dims), 1.0));
}

bool isFreeSurferVolumePath(const fs::path& path)
{
    // detail::lowerExtension knows double extensions: ".mgh.gz", not ".gz".
    const std::string extension = detail::lowerExtension(path);
    return extension == ".mgz" || extension == ".mgh" || extension == ".mgh.gz";
}

bool isMeshFile(const fs::path& path)
{
    const std::string extension = lowerExtension(path);
    for (const char* known : {".stl", ".obj", ".ply", ".off", ".gii"})
        if (extension == known) return true;
    std::error_code error;
    return fs::is_regular_file(path, error) && detail::hasFreeSurferSurfaceMagic(path);
}

Mesh readMesh(const fs::path& path, const MeshReadOptions& options)
{
    std::error_code error;
    const auto status = fs::status(path, error);
    // A FreeSurfer surface goes by its magic bytes, whatever its name (lh.pial, rh.white).
    if (status.type() == fs::file_type::regular && detail::hasFreeSurferSurfaceMagic(path))
        return detail::readFreeSurferSurface(path, options.surfaceCentreRas);
    // An unknown extension is reported even for a missing file: it is the first thing wrong.
    const MeshFormat format = formatOf(path, true);
    if (status.type() == fs::file_type::not_found) fail(path, "no such file");
    if (status.type() == fs::file_type::directory) fail(path, "is a directory");
    if (error) fail(path, "cannot read: " + error.message());

    if (format == MeshFormat::Gifti) return detail::readGifti(path);
    if (format != MeshFormat::Stl) {
        // OpenMesh's readers of these cannot take bad input (MeshReaders.cpp).
        Mesh mesh = format == MeshFormat::Ply   ? detail::readPly(path)
                    : format == MeshFormat::Off ? detail::readOff(path)
                                                : detail::readObj(path);
        if (mesh.triangles.empty()) fail(path, "no triangles");
        return mesh;
    }

    const QuietOpenMesh quiet;
    OmMesh om;
    OpenMesh::IO::Options readOptions;
    const bool ok = OpenMesh::IO::read_mesh(om, path.string(), readOptions);
    if (!ok) fail(path, "not a readable " + lowerExtension(path).substr(1) + " mesh");
    if (om.n_faces() == 0) fail(path, "no triangles");
    return fromOpenMesh(om);
}

void writeMesh(const Mesh& mesh, const fs::path& path)
{
    const MeshFormat format = formatOf(path, false);
    if (mesh.triangles.empty()) fail(path, "cannot write: the mesh has no triangles");
    // OBJ keeps colours as materials of parts only; vertex colours alone it writes plain.
    if (mesh.hasColours() && (format != MeshFormat::Obj || !mesh.trianglePart.empty())) {
        writeColoured(mesh, path, format);
        return;
    }
    const QuietOpenMesh quiet;
    OmMesh om = toOpenMesh(mesh);
    OpenMesh::IO::Options options;
    if (format == MeshFormat::Stl) {
        // STL stores a normal per triangle; without them OpenMesh writes zeros.
        om.request_face_normals();
        om.update_face_normals();
        options += OpenMesh::IO::Options::FaceNormal;
    }
    if (format == MeshFormat::Stl || format == MeshFormat::Ply)
        options += OpenMesh::IO::Options::Binary;

    writeAtomically(path, [&](const fs::path& temporary) {
        // OpenMesh chooses the writer by the temporary's extension, the same as the target's.
        if (!OpenMesh::IO::write_mesh(om, temporary.string(), options, kTextPrecision))
            fail(path, "cannot write mesh");
    });
}

} // namespace volclip::io
