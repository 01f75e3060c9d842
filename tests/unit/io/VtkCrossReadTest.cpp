// The files volclip writes, read with VTK 9.1's own readers: vtkNIFTIImageReader, vtkNrrdReader,
// vtkSTLReader, vtkOBJReader and vtkPLYReader. Each test asserts that VTK finds the same grid
// and the same values as were written, or the exact difference VTK's convention makes (said
// where it is asserted). The expected values and matrices are computed here independently of
// what was handed to the writer, so a writer that transposes, mirrors or misplaces anything fails.

#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/io/ImageWriter.h"
#include "volclip/io/Mesh.h"
#include "volclip/io/NiftiWriter.h"
#include "volclip/io/RawImage.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <vtkCallbackCommand.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkIdList.h>
#include <vtkImageData.h>
#include <vtkMatrix3x3.h>
#include <vtkMatrix4x4.h>
#include <vtkNIFTIImageReader.h>
#include <vtkNew.h>
#include <vtkNrrdReader.h>
#include <vtkOBJReader.h>
#include <vtkPLYReader.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkSTLReader.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkType.h>

#include <array>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace volclip::test {
namespace {

namespace fs = std::filesystem;
using io::RawImage;
using io::ScalarType;

// ---------------------------------------------------------------------------------------------
// Reading with VTK

/// Collects the errors and warnings a VTK algorithm reports (VTK prints them and carries on).
class VtkMessages {
public:
    explicit VtkMessages(vtkObject* object)
    {
        callback_->SetClientData(&messages_);
        callback_->SetCallback([](vtkObject*, unsigned long event, void* client, void* data) {
            auto* messages = static_cast<std::vector<std::string>*>(client);
            messages->push_back(
                std::string(event == vtkCommand::ErrorEvent ? "error: " : "warning: ") +
                (data ? static_cast<const char*>(data) : ""));
        });
        object->AddObserver(vtkCommand::ErrorEvent, callback_);
        object->AddObserver(vtkCommand::WarningEvent, callback_);
    }
    const std::vector<std::string>& messages() const { return messages_; }

private:
    vtkNew<vtkCallbackCommand> callback_;
    std::vector<std::string> messages_;
};

/// Run `reader` on `path`; a failure names every error or warning VTK reported.
template <typename Reader>
void readWithVtk(Reader* reader, const fs::path& path)
{
    const VtkMessages messages(reader);
    reader->SetFileName(path.c_str());
    reader->Update();
    std::string all;
    for (const std::string& message : messages.messages()) all += message + "\n";
    EXPECT_TRUE(messages.messages().empty()) << path << ":\n" << all;
}

/// The image's dimensions, as gtest prints them readably.
std::array<int, 3> dimensionsOf(vtkImageData* image)
{
    std::array<int, 3> dims{};
    image->GetDimensions(dims.data());
    return dims;
}

std::array<int, 3> asArray(glm::ivec3 v)
{
    return {v.x, v.y, v.z};
}

/// A vtkMatrix4x4 (row, column) in glm's column-major storage.
glm::dmat4 toGlm(vtkMatrix4x4* vtk)
{
    glm::dmat4 m(1.0);
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m[c][r] = vtk->GetElement(r, c);
    return m;
}

/// VTK 9.1 image data carries a direction matrix; neither reader here sets it.
void expectIdentityDirections(vtkImageData* image)
{
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            EXPECT_EQ(image->GetDirectionMatrix()->GetElement(r, c), r == c ? 1.0 : 0.0)
                << "direction row " << r << " column " << c;
}

// ---------------------------------------------------------------------------------------------
// Test images

/// A value of its own at every voxel of grids up to 100 x 10 x any: a swapped, mirrored or
/// shifted axis moves values to voxels where other values are expected.
double pattern(int i, int j, int k)
{
    return i + 100.0 * j + 1000.0 * k;
}

/// The stored value of voxel (i, j, k) for each type: negatives in int16, values above int16's
/// range in uint16 (a signedness mistake shows), fractions in float32 (all exact in float).
double storedAt(ScalarType type, int i, int j, int k)
{
    switch (type) {
    case ScalarType::Int16: return pattern(i, j, k) - 1500.0;
    case ScalarType::UInt16: return pattern(i, j, k) + 40000.0;
    case ScalarType::Float32: return 0.5 * pattern(i, j, k) + 0.25;
    default: break;
    }
    ADD_FAILURE() << "no pattern for " << io::scalarTypeName(type);
    return 0.0;
}

/// The VTK scalar type vtkImageData should have for each type of the test images.
int vtkTypeOf(ScalarType type)
{
    switch (type) {
    case ScalarType::Int16: return VTK_SHORT;
    case ScalarType::UInt16: return VTK_UNSIGNED_SHORT;
    case ScalarType::Float32: return VTK_FLOAT;
    default: return VTK_VOID;
    }
}

/// storedAt of every voxel as native-endian T, x fastest (RawImage's layout).
template <typename T>
std::vector<std::uint8_t> patternBytes(const io::Grid& grid, ScalarType type)
{
    std::vector<T> values;
    values.reserve(grid.voxelCount());
    for (int k = 0; k < grid.dims.z; ++k)
        for (int j = 0; j < grid.dims.y; ++j)
            for (int i = 0; i < grid.dims.x; ++i) values.push_back(T(storedAt(type, i, j, k)));
    return bytesOf(values);
}

/// An image of `type` holding storedAt on the grid (dims, worldFromVoxel).
RawImage patternImage(glm::ivec3 dims, const glm::dmat4& worldFromVoxel, ScalarType type)
{
    RawImage image;
    image.grid.dims = dims;
    image.grid.worldFromVoxel = worldFromVoxel;
    image.type = type;
    image.bytes = type == ScalarType::Int16    ? patternBytes<std::int16_t>(image.grid, type)
                  : type == ScalarType::UInt16 ? patternBytes<std::uint16_t>(image.grid, type)
                                               : patternBytes<float>(image.grid, type);
    return image;
}

/// Rotated about two axes, anisotropic (0.9, 1.1, 1.5 mm), off the origin; with `flipped` the
/// j axis points the other way (a negative determinant: volclip writes qfac -1).
glm::dmat4 obliqueGrid(bool flipped)
{
    glm::dmat4 m = glm::translate(glm::dmat4(1.0), glm::dvec3(12.5, -20.25, 31.0));
    m = glm::rotate(m, glm::radians(30.0), glm::dvec3(0.0, 0.0, 1.0));
    m = glm::rotate(m, glm::radians(-20.0), glm::dvec3(1.0, 0.0, 0.0));
    return glm::scale(m, glm::dvec3(0.9, flipped ? -1.1 : 1.1, 1.5));
}

const std::vector<ScalarType> kTypes = {ScalarType::Int16, ScalarType::UInt16, ScalarType::Float32};

/// Every voxel VTK read against storedAt, VTK's point (I, J, K) being volclip's voxel
/// (I, J, K) or, with `slicesReversed`, (I, J, nz - 1 - K). Stops at the first difference.
void expectPatternValues(vtkImageData* image, ScalarType type, glm::ivec3 dims, bool slicesReversed)
{
    ASSERT_EQ(image->GetNumberOfScalarComponents(), 1);
    EXPECT_EQ(image->GetScalarType(), vtkTypeOf(type));
    for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
            for (int i = 0; i < dims.x; ++i) {
                const int fileK = slicesReversed ? dims.z - 1 - k : k;
                ASSERT_EQ(image->GetScalarComponentAsDouble(i, j, k, 0),
                          storedAt(type, i, j, fileK))
                    << "VTK point (" << i << ", " << j << ", " << k << ")";
            }
}

// ---------------------------------------------------------------------------------------------
// NIfTI

class VtkReadsNifti : public ::testing::TestWithParam<std::string> {};

TEST_P(VtkReadsNifti, SameValuesAndTheSformBehindVtksSliceOrder)
{
    // 7 x 5 x 4: a swapped axis changes the dimensions, a mirrored one the values.
    const glm::ivec3 dims(7, 5, 4);
    const auto dir = scratchDir(GetParam() == ".nii" ? "VtkReadsNifti" : "VtkReadsNiftiGz");
    for (bool flipped : {false, true})
        for (ScalarType type : kTypes) {
            SCOPED_TRACE(std::string(flipped ? "flipped " : "rotated ") + io::scalarTypeName(type));
            const double slope = type == ScalarType::Int16 ? 2.0 : 1.0;
            const double intercept = type == ScalarType::Int16 ? -3.5 : 0.0;
            RawImage written = patternImage(dims, obliqueGrid(flipped), type);
            written.slope = slope;
            written.intercept = intercept;
            const fs::path path = dir / (std::string(flipped ? "flipped-" : "rotated-") +
                                         io::scalarTypeName(type) + GetParam());
            io::writeNifti(written, path);

            vtkNew<vtkNIFTIImageReader> reader;
            readWithVtk(reader.Get(), path);
            vtkImageData* image = reader->GetOutput();
            ASSERT_EQ(dimensionsOf(image), asArray(dims));

            // VTK's convention (vtkNIFTIImageReader.h and RequestInformation, VTK 9.1): the image
            // data has origin 0, spacing pixdim[1..3] and identity directions; the orientation
            // and the translation live only in GetSFormMatrix() / GetQFormMatrix(), which map
            // VTK's data coordinates (I * spacing, J * spacing, K * spacing) to RAS mm. VTK
            // keeps the index axes right-handed: where the qform's qfac is -1 (volclip writes
            // -1 exactly when worldFromVoxel has a negative determinant) it reverses the slice
            // order, K = nz - 1 - k, negates the sform's third column and moves its translation
            // to the last slice. Rows and columns are never reordered (FileLowerLeft is on).
            // So, with F the slice reversal (or identity):
            //     sform * diag(spacing, 1) = worldFromVoxel * F   (and the same for the qform,
            // since volclip's grid is a rotation times a scale). Slope and intercept are not
            // applied: VTK's scalars are the stored values, scl_slope/scl_inter reported apart.
            const bool reversed = glm::determinant(glm::dmat3(obliqueGrid(flipped))) < 0.0;
            EXPECT_EQ(reversed, flipped);
            EXPECT_EQ(reader->GetQFac(), reversed ? -1.0 : 1.0);
            const double* origin = image->GetOrigin();
            for (int a = 0; a < 3; ++a) EXPECT_EQ(origin[a], 0.0) << "origin axis " << a;
            const double* spacing = image->GetSpacing();
            // pixdim is float in the header.
            EXPECT_NEAR(spacing[0], 0.9, 1e-6);
            EXPECT_NEAR(spacing[1], 1.1, 1e-6);
            EXPECT_NEAR(spacing[2], 1.5, 1e-6);
            expectIdentityDirections(image);

            glm::dmat4 sliceReversal(1.0);
            if (reversed) {
                sliceReversal[2][2] = -1.0;
                sliceReversal[3][2] = dims.z - 1.0;
            }
            const glm::dmat4 expected = obliqueGrid(flipped) * sliceReversal;
            const glm::dmat4 vtkDataFromIndex =
                glm::scale(glm::dmat4(1.0), glm::dvec3(spacing[0], spacing[1], spacing[2]));
            ASSERT_NE(reader->GetSFormMatrix(), nullptr);
            ASSERT_NE(reader->GetQFormMatrix(), nullptr);
            // The header holds floats: 1e-5 mm over coordinates of about 30 mm.
            {
                SCOPED_TRACE("sform");
                expectMatrixNear(toGlm(reader->GetSFormMatrix()) * vtkDataFromIndex, expected,
                                 1e-5);
            }
            {
                SCOPED_TRACE("qform");
                expectMatrixNear(toGlm(reader->GetQFormMatrix()) * vtkDataFromIndex, expected,
                                 1e-5);
            }
            EXPECT_GT(reader->GetSFormMatrix()->Determinant(), 0.0);
            EXPECT_GT(reader->GetQFormMatrix()->Determinant(), 0.0);

            EXPECT_EQ(reader->GetRescaleSlope(), slope);
            EXPECT_EQ(reader->GetRescaleIntercept(), intercept);
            expectPatternValues(image, type, dims, reversed);
        }
}

INSTANTIATE_TEST_SUITE_P(Extensions, VtkReadsNifti, ::testing::Values(".nii", ".nii.gz"),
                         [](const auto& test) { return test.param == ".nii" ? "Nii" : "NiiGz"; });

// ---------------------------------------------------------------------------------------------
// NRRD

struct NrrdVariant {
    std::string name;
    std::string extension;
    bool gzip;
};

void PrintTo(const NrrdVariant& variant, std::ostream* out)
{
    *out << variant.name;
}

class VtkReadsNrrd : public ::testing::TestWithParam<NrrdVariant> {};

/// Negate x and y: RAS <-> LPS.
glm::dvec3 lpsFromRas(const glm::dvec3& ras)
{
    return {-ras.x, -ras.y, ras.z};
}

/// vtkNrrdReader (VTK 9.1, ReadHeader) takes a first axis of 9 samples or fewer for vector
/// components, whatever its kind (see FirstAxisOfNineOrFewerBecomesComponents below), so the
/// NRRD images have 11 samples along i: 11 x 7 x 4, still non-cubic.
const glm::ivec3 kNrrdDims(11, 7, 4);

/// Axis-aligned in LPS (the directions volclip writes are +0.9, +1.1, +1.5 along L, P, S),
/// off the origin: the only grids whose geometry vtkNrrdReader reproduces.
glm::dmat4 lpsAlignedGrid()
{
    glm::dmat4 m = glm::translate(glm::dmat4(1.0), glm::dvec3(-12.5, 20.25, -31.0));
    return glm::scale(m, glm::dvec3(-0.9, -1.1, 1.5));
}

TEST_P(VtkReadsNrrd, SameValuesAndLpsGridOfAnAxisAlignedImage)
{
    const NrrdVariant& variant = GetParam();
    const auto dir = scratchDir("VtkReadsNrrdAligned" + variant.name);
    for (ScalarType type : kTypes) {
        SCOPED_TRACE(io::scalarTypeName(type));
        const RawImage written = patternImage(kNrrdDims, lpsAlignedGrid(), type);
        const fs::path path = dir / (std::string(io::scalarTypeName(type)) + variant.extension);
        io::writeNrrd(written, path, {.gzip = variant.gzip});
        for (const fs::path& file : io::imageFilesWritten(path, variant.gzip))
            ASSERT_TRUE(fs::exists(file)) << file;

        vtkNew<vtkNrrdReader> reader;
        readWithVtk(reader.Get(), path);
        vtkImageData* image = reader->GetOutput();
        ASSERT_EQ(dimensionsOf(image), asArray(kNrrdDims));
        // VTK keeps the file's LPS coordinates (no conversion to RAS): its point (I, J, K) is
        // space origin + (I, J, K) * spacing, which for this grid is the LPS position of
        // volclip's voxel centre (i, j, k) = (I, J, K). With `space: left-posterior-superior`
        // vtkNrrdReader leaves FileLowerLeft on: no row is flipped.
        expectIdentityDirections(image);
        for (int k = 0; k < kNrrdDims.z; ++k)
            for (int j = 0; j < kNrrdDims.y; ++j)
                for (int i = 0; i < kNrrdDims.x; ++i) {
                    int ijk[3] = {i, j, k};
                    double point[3];
                    image->GetPoint(image->ComputePointId(ijk), point);
                    const glm::dvec3 expected =
                        lpsFromRas(glm::dvec3(lpsAlignedGrid() * glm::dvec4(i, j, k, 1.0)));
                    // Text written with the shortest exact decimals: only the spacing's square
                    // root (VTK takes the direction's length) rounds.
                    for (int a = 0; a < 3; ++a)
                        ASSERT_NEAR(point[a], expected[a], 1e-9)
                            << "voxel (" << i << ", " << j << ", " << k << ") axis " << a;
                }
        expectPatternValues(image, type, kNrrdDims, false);
    }
}

TEST_P(VtkReadsNrrd, ObliqueImageKeepsValuesSpacingAndOriginButNotDirections)
{
    // What vtkNrrdReader (VTK 9.1) ignores: `space directions` only give the spacing (each
    // direction's length); their orientation is dropped ("We don't support orientation, but we
    // do support spacing"), the image's direction matrix stays the identity. `space origin` is
    // the image's origin, in LPS as written. The values are those of the file, unreordered.
    const NrrdVariant& variant = GetParam();
    const auto dir = scratchDir("VtkReadsNrrdOblique" + variant.name);
    for (bool flipped : {false, true}) {
        SCOPED_TRACE(flipped ? "flipped" : "rotated");
        const ScalarType type = flipped ? ScalarType::Float32 : ScalarType::Int16;
        const RawImage written = patternImage(kNrrdDims, obliqueGrid(flipped), type);
        const fs::path path =
            dir / (std::string(flipped ? "flipped" : "rotated") + variant.extension);
        io::writeNrrd(written, path, {.gzip = variant.gzip});

        vtkNew<vtkNrrdReader> reader;
        readWithVtk(reader.Get(), path);
        vtkImageData* image = reader->GetOutput();
        ASSERT_EQ(dimensionsOf(image), asArray(kNrrdDims));
        const double* spacing = image->GetSpacing();
        EXPECT_NEAR(spacing[0], 0.9, 1e-12);
        EXPECT_NEAR(spacing[1], 1.1, 1e-12);
        EXPECT_NEAR(spacing[2], 1.5, 1e-12);
        const double* origin = image->GetOrigin();
        const glm::dvec3 expectedOrigin = lpsFromRas(glm::dvec3(12.5, -20.25, 31.0));
        for (int a = 0; a < 3; ++a) EXPECT_DOUBLE_EQ(origin[a], expectedOrigin[a]) << "axis " << a;
        expectIdentityDirections(image);
        expectPatternValues(image, type, kNrrdDims, false);
    }
}

INSTANTIATE_TEST_SUITE_P(Variants, VtkReadsNrrd,
                         ::testing::Values(NrrdVariant{"NrrdGzip", ".nrrd", true},
                                           NrrdVariant{"NrrdRaw", ".nrrd", false},
                                           NrrdVariant{"NhdrGzip", ".nhdr", true},
                                           NrrdVariant{"NhdrRaw", ".nhdr", false}),
                         [](const auto& test) { return test.param.name; });

TEST(VtkReadsNrrdTest, FirstAxisOfNineOrFewerBecomesComponents)
{
    // The documented difference that makes the NRRD tests above use 11 samples along i: VTK
    // 9.1's vtkNrrdReader guesses that a fastest axis of at most 9 samples holds vector
    // components (it does not look at `kinds: domain domain domain`). A 7 x 5 x 4 volume
    // becomes a 5 x 4 image of 7 components; the values keep their order in memory.
    const glm::ivec3 dims(7, 5, 4);
    const fs::path path = scratchDir("VtkReadsNrrdSmallFirstAxis") / "small.nrrd";
    io::writeNrrd(patternImage(dims, lpsAlignedGrid(), ScalarType::Int16), path, {.gzip = false});
    vtkNew<vtkNrrdReader> reader;
    readWithVtk(reader.Get(), path);
    vtkImageData* image = reader->GetOutput();
    EXPECT_EQ(dimensionsOf(image), (std::array<int, 3>{5, 4, 1}));
    ASSERT_EQ(image->GetNumberOfScalarComponents(), 7);
    for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
            for (int i = 0; i < dims.x; ++i)
                ASSERT_EQ(image->GetScalarComponentAsDouble(j, k, 0, i),
                          storedAt(ScalarType::Int16, i, j, k))
                    << "voxel (" << i << ", " << j << ", " << k << ")";
}

// ---------------------------------------------------------------------------------------------
// Meshes

/// A closed, irregular octahedron off the origin: 6 vertices, 8 triangles (counter-clockwise
/// seen from outside), no two coordinates alike, so a swapped axis, a mirrored mesh or a
/// reversed winding all show; coordinates of 7 significant digits, which text written with
/// fewer loses by more than 1e-5 mm. Two parts of 4 triangles each, a colour per vertex.
io::Mesh testMesh(bool colours)
{
    io::Mesh mesh;
    const glm::vec3 c(-31.23457f, 12.56789f, 7.753142f);
    mesh.positions = {c + glm::vec3(10.54321f, 0.2718282f, -0.5772157f),
                      c + glm::vec3(-9.753186f, 0.4142136f, 0.1234567f),
                      c + glm::vec3(0.3819660f, 12.24745f, 0.7320508f),
                      c + glm::vec3(-0.6180340f, -11.53701f, 0.8660254f),
                      c + glm::vec3(0.0625313f, 0.3141593f, 14.49138f),
                      c + glm::vec3(0.1887211f, -0.4472136f, -13.22876f)};
    // +x 0, -x 1, +y 2, -y 3, +z 4, -z 5.
    mesh.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                      {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    if (colours) {
        // A blank in a name: the OBJ material is "upper_half".
        mesh.parts = {{"upper half", {230, 25, 75}}, {"lower", {0, 130, 200}}};
        mesh.trianglePart = {0, 0, 0, 0, 1, 1, 1, 1};
        mesh.vertexColours = {{255, 0, 0},   {0, 255, 0},   {0, 0, 255},
                              {255, 255, 0}, {0, 255, 255}, {128, 64, 32}};
    }
    return mesh;
}

using Triangle = std::array<glm::dvec3, 3>;

/// Whether two triangles have the same corners in the same cyclic order (the same winding),
/// within `tolerance` mm per coordinate.
bool sameTriangle(const Triangle& a, const Triangle& b, double tolerance)
{
    for (int shift = 0; shift < 3; ++shift) {
        bool same = true;
        for (int c = 0; c < 3 && same; ++c) {
            const glm::dvec3 d = glm::abs(a[std::size_t(c)] - b[std::size_t((c + shift) % 3)]);
            same = d.x <= tolerance && d.y <= tolerance && d.z <= tolerance;
        }
        if (same) return true;
    }
    return false;
}

/// The triangles of VTK's polygons by their corner positions; every cell must be a triangle.
std::vector<Triangle> vtkTriangles(vtkPolyData* poly)
{
    std::vector<Triangle> triangles;
    EXPECT_EQ(poly->GetNumberOfVerts() + poly->GetNumberOfLines() + poly->GetNumberOfStrips(), 0);
    vtkCellArray* polys = poly->GetPolys();
    polys->InitTraversal();
    vtkNew<vtkIdList> ids;
    while (polys->GetNextCell(ids)) {
        EXPECT_EQ(ids->GetNumberOfIds(), 3);
        if (ids->GetNumberOfIds() != 3) continue;
        Triangle t;
        for (int c = 0; c < 3; ++c) {
            double p[3];
            poly->GetPoint(ids->GetId(c), p);
            t[std::size_t(c)] = glm::dvec3(p[0], p[1], p[2]);
        }
        triangles.push_back(t);
    }
    return triangles;
}

/// VTK's triangles, in any order, against the mesh's, one to one: each of the mesh's matched by
/// exactly one of VTK's with the same corners and winding. Returns, per VTK triangle, the index
/// of the mesh's triangle it matched (-1: none).
std::vector<int> expectSameTriangles(const std::vector<Triangle>& read, const io::Mesh& mesh)
{
    EXPECT_EQ(read.size(), mesh.triangles.size());
    std::vector<int> matched(read.size(), -1);
    std::vector<bool> used(mesh.triangles.size(), false);
    for (std::size_t r = 0; r < read.size(); ++r) {
        for (std::size_t t = 0; t < mesh.triangles.size() && matched[r] < 0; ++t) {
            const Triangle expected = {glm::dvec3(mesh.positions[mesh.triangles[t].x]),
                                       glm::dvec3(mesh.positions[mesh.triangles[t].y]),
                                       glm::dvec3(mesh.positions[mesh.triangles[t].z])};
            if (!used[t] && sameTriangle(read[r], expected, 1e-5)) {
                used[t] = true;
                matched[r] = int(t);
            }
        }
        const Triangle& t = read[r];
        EXPECT_GE(matched[r], 0) << "VTK's triangle " << r << " (" << t[0].x << ", " << t[0].y
                                 << ", " << t[0].z << ") (" << t[1].x << ", " << t[1].y << ", "
                                 << t[1].z << ") (" << t[2].x << ", " << t[2].y << ", " << t[2].z
                                 << ") is none of the mesh's";
    }
    return matched;
}

/// The mesh vertex at `p` (within 1e-5 mm), or -1.
int vertexAt(const io::Mesh& mesh, const glm::dvec3& p)
{
    for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
        const glm::dvec3 d = glm::abs(glm::dvec3(mesh.positions[v]) - p);
        if (d.x <= 1e-5 && d.y <= 1e-5 && d.z <= 1e-5) return int(v);
    }
    return -1;
}

/// What vtkOBJReader (VTK 9.1) makes of the `usemtl` groups of a coloured OBJ: the cell array
/// "MaterialIds", the field arrays "MaterialNames" and "MaterialLibraries" (the `mtllib` line).
/// The ids count the materials from 1 in the order of their first `usemtl` (0 would be faces
/// before any, "NO_MATERIAL"), but 9.1 lists the first material's name at index 0 of
/// MaterialNames and "NO_MATERIAL" at index 1 (checked: `usemtl` zeta, alpha, mid give ids
/// 1, 2, 3 and names [zeta, NO_MATERIAL, alpha, mid]); from id 2 on, names[id] is the name.
void expectObjMaterials(vtkPolyData* poly, const io::Mesh& mesh, const std::vector<int>& matched)
{
    vtkDataArray* ids = poly->GetCellData()->GetArray("MaterialIds");
    auto* names =
        vtkStringArray::SafeDownCast(poly->GetFieldData()->GetAbstractArray("MaterialNames"));
    auto* libraries =
        vtkStringArray::SafeDownCast(poly->GetFieldData()->GetAbstractArray("MaterialLibraries"));
    ASSERT_NE(ids, nullptr);
    ASSERT_NE(names, nullptr);
    ASSERT_NE(libraries, nullptr);
    ASSERT_EQ(libraries->GetNumberOfValues(), 1);
    EXPECT_EQ(std::string(libraries->GetValue(0)), "octahedron.mtl");
    ASSERT_EQ(names->GetNumberOfValues(), vtkIdType(mesh.parts.size() + 1));
    EXPECT_EQ(std::string(names->GetValue(1)), "NO_MATERIAL");
    const auto nameOf = [&](int id) { return std::string(names->GetValue(id == 1 ? 0 : id)); };
    ASSERT_EQ(ids->GetNumberOfTuples(), vtkIdType(matched.size()));
    for (std::size_t r = 0; r < matched.size(); ++r) {
        if (matched[r] < 0) continue;
        const io::Mesh::Part& part = mesh.parts[mesh.trianglePart[std::size_t(matched[r])]];
        std::string expected = part.name;
        for (char& ch : expected)
            if (ch == ' ') ch = '_';
        const int id = int(ids->GetComponent(vtkIdType(r), 0));
        ASSERT_GE(id, 1);
        ASSERT_LE(id, int(mesh.parts.size()));
        EXPECT_EQ(nameOf(id), expected) << "triangle " << matched[r] << ", material id " << id;
    }
}

struct MeshCase {
    std::string extension;
    bool colours;
};

void PrintTo(const MeshCase& c, std::ostream* out)
{
    *out << c.extension << (c.colours ? " with colours" : " plain");
}

class VtkReadsMesh : public ::testing::TestWithParam<MeshCase> {};

template <typename Reader>
vtkSmartPointer<vtkPolyData> readMeshWithVtk(const fs::path& path)
{
    vtkNew<Reader> reader;
    readWithVtk(reader.Get(), path);
    return reader->GetOutput();
}

TEST_P(VtkReadsMesh, SameTrianglesAndWindingAsWritten)
{
    const MeshCase& c = GetParam();
    const std::string name = c.extension.substr(1) + (c.colours ? "Colours" : "Plain");
    const fs::path path = scratchDir("VtkReadsMesh" + name) / ("octahedron" + c.extension);
    const io::Mesh mesh = testMesh(c.colours);
    io::writeMesh(mesh, path);

    vtkSmartPointer<vtkPolyData> poly;
    if (c.extension == ".stl") poly = readMeshWithVtk<vtkSTLReader>(path);
    if (c.extension == ".obj") poly = readMeshWithVtk<vtkOBJReader>(path);
    if (c.extension == ".ply") poly = readMeshWithVtk<vtkPLYReader>(path);
    ASSERT_TRUE(poly);
    // Points: STL stores three corners per facet and vtkSTLReader merges equal positions
    // (Merging is on by default), so all three readers give one point per distinct position,
    // the mesh's vertices (none of them alike).
    ASSERT_EQ(poly->GetNumberOfPoints(), vtkIdType(mesh.positions.size()));
    for (vtkIdType p = 0; p < poly->GetNumberOfPoints(); ++p) {
        double point[3];
        poly->GetPoint(p, point);
        EXPECT_GE(vertexAt(mesh, glm::dvec3(point[0], point[1], point[2])), 0)
            << "VTK's point " << p;
    }
    const std::vector<Triangle> triangles = vtkTriangles(poly);
    const std::vector<int> matched = expectSameTriangles(triangles, mesh);

    vtkDataArray* pointColours = poly->GetPointData()->GetArray("RGB");
    vtkDataArray* cellColours = poly->GetCellData()->GetArray("RGB");
    if (c.extension == ".obj" && c.colours) {
        SCOPED_TRACE("OBJ materials");
        expectObjMaterials(poly, mesh, matched);
    }
    // Colours: only vtkPLYReader reads any. vtkSTLReader ignores the facets' attribute bytes and
    // vtkOBJReader the .mtl's `Kd` (VTK 9.1 reads neither), so their output has no colour arrays.
    if (c.extension != ".ply" || !c.colours) {
        EXPECT_EQ(pointColours, nullptr);
        EXPECT_EQ(cellColours, nullptr);
        return;
    }
    // PLY: `red green blue` per vertex become the point array "RGB", per face the cell array
    // "RGB" (unsigned char, 3 components), both read exactly.
    ASSERT_NE(pointColours, nullptr);
    ASSERT_EQ(pointColours->GetNumberOfComponents(), 3);
    EXPECT_EQ(pointColours->GetDataType(), VTK_UNSIGNED_CHAR);
    for (vtkIdType p = 0; p < poly->GetNumberOfPoints(); ++p) {
        double point[3];
        poly->GetPoint(p, point);
        const int v = vertexAt(mesh, glm::dvec3(point[0], point[1], point[2]));
        if (v < 0) continue;
        for (int ch = 0; ch < 3; ++ch)
            EXPECT_EQ(pointColours->GetComponent(p, ch),
                      int(mesh.vertexColours[std::size_t(v)][ch]))
                << "vertex " << v << " channel " << ch;
    }
    ASSERT_NE(cellColours, nullptr);
    ASSERT_EQ(cellColours->GetNumberOfComponents(), 3);
    ASSERT_EQ(cellColours->GetNumberOfTuples(), vtkIdType(triangles.size()));
    for (std::size_t r = 0; r < triangles.size(); ++r) {
        if (matched[r] < 0) continue;
        const glm::u8vec3 colour = mesh.parts[mesh.trianglePart[std::size_t(matched[r])]].colour;
        for (int ch = 0; ch < 3; ++ch)
            EXPECT_EQ(cellColours->GetComponent(vtkIdType(r), ch), int(colour[ch]))
                << "triangle " << matched[r] << " channel " << ch;
    }
}

INSTANTIATE_TEST_SUITE_P(Formats, VtkReadsMesh,
                         ::testing::Values(MeshCase{".stl", false}, MeshCase{".stl", true},
                                           MeshCase{".obj", false}, MeshCase{".obj", true},
                                           MeshCase{".ply", false}, MeshCase{".ply", true}),
                         [](const auto& test) {
                             return test.param.extension.substr(1) +
                                    (test.param.colours ? "Colours" : "Plain");
                         });

} // namespace
} // namespace volclip::test
