#pragma once

#include "volclip/io/Mesh.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

namespace volclip::render {

/// Exact ray-mesh intersection over a bounding volume hierarchy, for the reference renderer's
/// clipping: every crossing of a ray with a closed mesh, so visibility follows from parity.
class RayMeshIntersector {
public:
    /// Copies the mesh's triangles (world mm).
    explicit RayMeshIntersector(const io::Mesh& mesh);

    /// Ray parameters t (origin + t * direction) of all crossings with t in [tMin, tMax],
    /// sorted ascending, appended to `crossings` after clearing it.
    void intersect(const glm::dvec3& origin, const glm::dvec3& direction, double tMin, double tMax,
                   std::vector<double>& crossings) const;

    /// A crossing and the (unit) normal of the triangle crossed, in the mesh's space.
    struct Hit {
        double t;
        glm::dvec3 normal;
        std::uint32_t triangle; // index into the mesh's triangles
    };
    /// The same as `intersect`, with the normal of each crossing.
    void intersectWithNormals(const glm::dvec3& origin, const glm::dvec3& direction, double tMin,
                              double tMax, std::vector<Hit>& hits) const;

    /// The corners of a triangle of the mesh.
    void corners(std::uint32_t triangle, glm::dvec3 (&out)[3]) const
    {
        out[0] = a_[triangle];
        out[1] = b_[triangle];
        out[2] = c_[triangle];
    }

    /// Whether a point is inside the closed mesh (parity of crossings along +x).
    bool contains(const glm::dvec3& point) const;

private:
    struct Node {
        glm::dvec3 boxMin;
        glm::dvec3 boxMax;
        std::uint32_t first; // leaf: first triangle; inner: index of the left child
        std::uint32_t count; // leaf: number of triangles; inner: 0
        std::uint32_t right; // inner: index of the right child
    };
    std::uint32_t build(std::uint32_t first, std::uint32_t count);

    std::vector<glm::dvec3> a_;
    std::vector<glm::dvec3> b_;
    std::vector<glm::dvec3> c_;
    std::vector<std::uint32_t> order_;
    std::vector<Node> nodes_;
};

} // namespace volclip::render
