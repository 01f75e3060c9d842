#include "volclip/segmentation/Surface.h"

#include "volclip/core/Error.h"

#include <vtkCellArray.h>
#include <vtkDiscreteFlyingEdges3D.h>
#include <vtkIdList.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkWindowedSincPolyDataFilter.h>

#include <algorithm>
#include <cstdint>
#include <cstring>

namespace volclip::segmentation {

namespace {

/// Zero voxels around the mask's bounding box. One is enough to close the surface where the
/// mask meets the volume's border; the second keeps the surface clear of the crop's faces, so
/// nothing depends on how the filters treat the image boundary.
constexpr int kPaddingVoxels = 2;

/// The mask cropped to its bounding box plus padding, as an image in voxel index units whose
/// voxel (0, 0, 0) is voxel `origin` of the mask.
vtkSmartPointer<vtkImageData> croppedImage(const Mask& mask, glm::ivec3 min, glm::ivec3 max,
                                           glm::ivec3& origin)
{
    origin = min - kPaddingVoxels;
    const glm::ivec3 dims = max - min + 1 + 2 * kPaddingVoxels;

    auto image = vtkSmartPointer<vtkImageData>::New();
    image->SetDimensions(dims.x, dims.y, dims.z);
    image->AllocateScalars(VTK_UNSIGNED_CHAR, 1);
    auto* voxels = static_cast<std::uint8_t*>(image->GetScalarPointer());
    std::memset(voxels, 0, std::size_t(dims.x) * std::size_t(dims.y) * std::size_t(dims.z));
    const glm::ivec3 size = max - min + 1;
    for (int k = 0; k < size.z; ++k) {
        for (int j = 0; j < size.y; ++j) {
            const std::uint8_t* from = &mask.inside[mask.grid.index(min.x, min.y + j, min.z + k)];
            std::uint8_t* to = voxels +
                               (std::size_t(k + kPaddingVoxels) * std::size_t(dims.y) +
                                std::size_t(j + kPaddingVoxels)) *
                                   std::size_t(dims.x) +
                               kPaddingVoxels;
            // Any non-zero byte is inside; the contour value below is exactly 1.
            for (int i = 0; i < size.x; ++i) to[i] = from[i] != 0 ? 1 : 0;
        }
    }
    return image;
}

double signedVolume(const io::Mesh& mesh)
{
    double sum = 0.0;
    for (const glm::uvec3& t : mesh.triangles) {
        const glm::dvec3 a(mesh.positions[t.x]);
        const glm::dvec3 b(mesh.positions[t.y]);
        const glm::dvec3 c(mesh.positions[t.z]);
        sum += glm::dot(a, glm::cross(b, c));
    }
    return sum / 6.0;
}

} // namespace

io::Mesh surfaceFromMask(const Mask& mask, const SurfaceOptions& options)
{
    VOLCLIP_CHECK(mask.inside.size() == mask.grid.voxelCount());
    glm::ivec3 min, max;
    mask.bounds(min, max);
    if (glm::any(glm::greaterThan(min, max)))
        throw Error("label selection is empty: no voxel to make a surface of");

    const auto report = [&](double fraction) {
        if (options.progress) options.progress(fraction);
    };
    glm::ivec3 origin;
    const vtkSmartPointer<vtkImageData> image = croppedImage(mask, min, max, origin);
    report(0.05);

    // The shares of the whole: about what each part takes of a label map's surface. VTK 9.1's
    // flying edges and windowed-sinc filters report no progress of their own.
    const double contoured = options.smoothIterations > 0 ? 0.3 : 0.9;
    vtkNew<vtkDiscreteFlyingEdges3D> contour;
    contour->SetInputData(image);
    contour->SetValue(0, 1.0);
    contour->ComputeNormalsOff();
    contour->ComputeGradientsOff();
    contour->ComputeScalarsOff();
    contour->Update();
    vtkSmartPointer<vtkPolyData> surface = contour->GetOutput();
    report(contoured);

    if (options.smoothIterations > 0) {
        vtkNew<vtkWindowedSincPolyDataFilter> smoother;
        smoother->SetInputData(surface);
        smoother->SetNumberOfIterations(options.smoothIterations);
        smoother->SetPassBand(options.passBand);
        // Normalized coordinates make the pass band independent of the mask's size.
        smoother->NormalizeCoordinatesOn();
        // The surface is closed; feature edges would keep the voxel staircase.
        smoother->BoundarySmoothingOff();
        smoother->FeatureEdgeSmoothingOff();
        smoother->NonManifoldSmoothingOn();
        smoother->Update();
        surface = smoother->GetOutput();
        report(0.9);
    }

    io::Mesh mesh;
    vtkPoints* points = surface->GetPoints();
    if (points == nullptr || surface->GetNumberOfPolys() == 0)
        throw Error("label selection gives no surface");

    // Flying edges works in the crop's index space; the grid's transform takes it to world mm.
    glm::dmat4 voxelFromCrop(1.0);
    voxelFromCrop[3] = glm::dvec4(glm::dvec3(origin), 1.0);
    const glm::dmat4 worldFromCrop = mask.grid.worldFromVoxel * voxelFromCrop;
    mesh.positions.resize(std::size_t(points->GetNumberOfPoints()));
    for (vtkIdType i = 0; i < points->GetNumberOfPoints(); ++i) {
        double p[3];
        points->GetPoint(i, p);
        mesh.positions[std::size_t(i)] =
            glm::vec3(worldFromCrop * glm::dvec4(p[0], p[1], p[2], 1.0));
    }

    vtkCellArray* polys = surface->GetPolys();
    mesh.triangles.reserve(std::size_t(polys->GetNumberOfCells()));
    vtkNew<vtkIdList> cell;
    for (vtkIdType c = 0; c < polys->GetNumberOfCells(); ++c) {
        polys->GetCellAtId(c, cell);
        // Flying edges gives triangles; a fan keeps this correct should a polygon appear.
        for (vtkIdType corner = 1; corner + 1 < cell->GetNumberOfIds(); ++corner) {
            const glm::uvec3 t(unsigned(cell->GetId(0)), unsigned(cell->GetId(corner)),
                               unsigned(cell->GetId(corner + 1)));
            if (t.x == t.y || t.y == t.z || t.z == t.x) continue;
            mesh.triangles.push_back(t);
        }
    }

    // A mirroring worldFromVoxel (negative determinant) turns the triangles inside out.
    if (signedVolume(mesh) < 0.0) {
        for (glm::uvec3& t : mesh.triangles) std::swap(t.y, t.z);
    }
    return mesh;
}

} // namespace volclip::segmentation
