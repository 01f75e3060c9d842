#include "volclip/segmentation/SurfaceLabels.h"

#include "volclip/core/Error.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <map>

namespace volclip::segmentation {

namespace {

class InsideSampler {
public:
    InsideSampler(const io::LabelMap& labels, const std::vector<std::uint16_t>& ids)
        : labels_(labels), voxelFromWorld_(labels.grid.voxelFromWorld()), selected_(65536, false),
          fallback_(ids.front())
    {
        for (std::uint16_t id : ids) selected_[id] = true;
        const glm::dvec3 spacing = labels.grid.spacingMm();
        stepMm_ = 0.5 * std::min({spacing.x, spacing.y, spacing.z});
    }

    std::uint16_t labelInside(const glm::dvec3& point, const glm::dvec3& outward) const
    {
        const double length = glm::length(outward);
        const glm::dvec3 inward = length > 0.0 ? -outward / length : glm::dvec3(0.0);
        for (int step = 0; step <= 8; ++step) {
            const std::uint16_t label = at(point + inward * (stepMm_ * step));
            if (selected_[label]) return label;
        }
        // The most frequent selected label around the point.
        const glm::dvec3 voxel(voxelFromWorld_ * glm::dvec4(point, 1.0));
        const glm::ivec3 centre(glm::round(voxel));
        std::map<std::uint16_t, int> votes;
        for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const std::uint16_t label = atVoxel(centre + glm::ivec3(dx, dy, dz));
                    if (selected_[label]) ++votes[label];
                }
        if (votes.empty()) return fallback_;
        return std::max_element(votes.begin(), votes.end(),
                                [](const auto& a, const auto& b) { return a.second < b.second; })
            ->first;
    }

private:
    std::uint16_t at(const glm::dvec3& world) const
    {
        const glm::dvec3 voxel(voxelFromWorld_ * glm::dvec4(world, 1.0));
        return atVoxel(glm::ivec3(glm::round(voxel)));
    }
    std::uint16_t atVoxel(const glm::ivec3& v) const
    {
        const glm::ivec3 dims = labels_.grid.dims;
        if (glm::any(glm::lessThan(v, glm::ivec3(0))) || glm::any(glm::greaterThanEqual(v, dims)))
            return 0;
        return labels_.labels[labels_.grid.index(v.x, v.y, v.z)];
    }

    const io::LabelMap& labels_;
    glm::dmat4 voxelFromWorld_;
    std::vector<bool> selected_;
    std::uint16_t fallback_;
    double stepMm_ = 0.5;
};

} // namespace

SurfaceLabels labelsInsideSurface(const io::Mesh& mesh, const io::LabelMap& labels,
                                  const std::vector<std::uint16_t>& ids)
{
    VOLCLIP_CHECK(!ids.empty());
    const InsideSampler sampler(labels, ids);
    SurfaceLabels result;
    result.triangle.resize(mesh.triangles.size());
    // Area-weighted vertex normals: the cross products, unnormalized, summed.
    std::vector<glm::dvec3> vertexNormal(mesh.positions.size(), glm::dvec3(0.0));
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
        const glm::uvec3& tri = mesh.triangles[t];
        const glm::dvec3 a(mesh.positions[tri.x]), b(mesh.positions[tri.y]),
            c(mesh.positions[tri.z]);
        const glm::dvec3 normal = glm::cross(b - a, c - a);
        for (int corner = 0; corner < 3; ++corner) vertexNormal[tri[corner]] += normal;
        result.triangle[t] = sampler.labelInside((a + b + c) / 3.0, normal);
    }
    result.vertex.resize(mesh.positions.size());
    for (std::size_t v = 0; v < mesh.positions.size(); ++v)
        result.vertex[v] = sampler.labelInside(glm::dvec3(mesh.positions[v]), vertexNormal[v]);
    return result;
}

} // namespace volclip::segmentation
