#include "volclip/render/RayMeshIntersector.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace volclip::render {

namespace {

constexpr std::uint32_t kLeafSize = 4;

} // namespace

RayMeshIntersector::RayMeshIntersector(const io::Mesh& mesh)
{
    const std::size_t count = mesh.triangles.size();
    a_.reserve(count);
    b_.reserve(count);
    c_.reserve(count);
    for (const glm::uvec3& t : mesh.triangles) {
        a_.push_back(glm::dvec3(mesh.positions[t.x]));
        b_.push_back(glm::dvec3(mesh.positions[t.y]));
        c_.push_back(glm::dvec3(mesh.positions[t.z]));
    }
    order_.resize(count);
    for (std::uint32_t i = 0; i < count; ++i) order_[i] = i;
    nodes_.reserve(2 * count / kLeafSize + 1);
    if (count > 0) build(0, std::uint32_t(count));
}

std::uint32_t RayMeshIntersector::build(std::uint32_t first, std::uint32_t count)
{
    glm::dvec3 lo(std::numeric_limits<double>::infinity());
    glm::dvec3 hi(-std::numeric_limits<double>::infinity());
    glm::dvec3 centreLo = lo;
    glm::dvec3 centreHi = hi;
    for (std::uint32_t i = first; i < first + count; ++i) {
        const std::uint32_t t = order_[i];
        lo = glm::min(lo, glm::min(a_[t], glm::min(b_[t], c_[t])));
        hi = glm::max(hi, glm::max(a_[t], glm::max(b_[t], c_[t])));
        const glm::dvec3 centre = (a_[t] + b_[t] + c_[t]) / 3.0;
        centreLo = glm::min(centreLo, centre);
        centreHi = glm::max(centreHi, centre);
    }
    const std::uint32_t index = std::uint32_t(nodes_.size());
    nodes_.push_back({lo, hi, first, count, 0});
    if (count <= kLeafSize) return index;
    // Median split along the widest spread of triangle centres.
    const glm::dvec3 extent = centreHi - centreLo;
    const int axis =
        extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    const std::uint32_t half = count / 2;
    std::nth_element(order_.begin() + first, order_.begin() + first + half,
                     order_.begin() + first + count, [&](std::uint32_t p, std::uint32_t q) {
                         return a_[p][axis] + b_[p][axis] + c_[p][axis] <
                                a_[q][axis] + b_[q][axis] + c_[q][axis];
                     });
    const std::uint32_t left = build(first, half);
    const std::uint32_t right = build(first + half, count - half);
    nodes_[index].first = left;
    nodes_[index].count = 0;
    nodes_[index].right = right;
    return index;
}

void RayMeshIntersector::intersect(const glm::dvec3& origin, const glm::dvec3& direction,
                                   double tMin, double tMax, std::vector<double>& crossings) const
{
    std::vector<Hit> hits;
    intersectWithNormals(origin, direction, tMin, tMax, hits);
    crossings.clear();
    for (const Hit& hit : hits) crossings.push_back(hit.t);
}

namespace {

/// The ray in the space of Woop, Benthin and Wald, "Watertight Ray/Triangle Intersection"
/// (JCGT 2(1), 2013): axes permuted so that z is the direction's largest component, and
/// sheared so that the ray runs along +z from the origin.
struct ShearedRay {
    int kx = 0, ky = 1, kz = 2;
    double sx = 0.0, sy = 0.0, sz = 1.0;

    explicit ShearedRay(const glm::dvec3& direction)
    {
        const glm::dvec3 a = glm::abs(direction);
        kz = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
        kx = (kz + 1) % 3;
        ky = (kx + 1) % 3;
        if (direction[kz] < 0.0) std::swap(kx, ky); // keeps the triangles' winding
        sx = direction[kx] / direction[kz];
        sy = direction[ky] / direction[kz];
        sz = 1.0 / direction[kz];
    }

    /// A vertex relative to the ray's origin: (x, y) in the plane across the ray, and the
    /// scaled depth z.
    glm::dvec3 vertex(const glm::dvec3& p, const glm::dvec3& origin) const
    {
        const glm::dvec3 r = p - origin;
        return {r[kx] - sx * r[kz], r[ky] - sy * r[kz], sz * r[kz]};
    }
};

/// Whether a point that lies on a triangle's edge (its edge function is exactly 0) belongs to
/// the triangle: for one of any two triangles that share the edge and face the same way along
/// the ray, whose edge runs the other way round. `edge` is the edge's direction in the sheared
/// plane, in the order of the triangle's corners turned to face the ray.
bool ownsEdge(const glm::dvec2& edge)
{
    return edge.y < 0.0 || (edge.y == 0.0 && edge.x > 0.0);
}

} // namespace

void RayMeshIntersector::intersectWithNormals(const glm::dvec3& origin, const glm::dvec3& direction,
                                              double tMin, double tMax,
                                              std::vector<Hit>& crossings) const
{
    crossings.clear();
    if (nodes_.empty()) return;
    const ShearedRay ray(direction);
    const glm::dvec3 inverse = 1.0 / direction;
    // Whether the ray's stretch [tMin, tMax] meets a node's box. Along an axis the direction
    // does not move on, the box is met everywhere or nowhere: the slab arithmetic would give
    // 0 * inf = NaN where the ray lies in a face's plane (an axis-aligned ray through the pole
    // of a sphere, a view's central column), and must not decide there.
    const auto meets = [&](const Node& node) {
        double enter = tMin, exit = tMax;
        for (int axis = 0; axis < 3; ++axis) {
            if (direction[axis] == 0.0) {
                if (origin[axis] < node.boxMin[axis] || origin[axis] > node.boxMax[axis])
                    return false;
                continue;
            }
            const double t0 = (node.boxMin[axis] - origin[axis]) * inverse[axis];
            const double t1 = (node.boxMax[axis] - origin[axis]) * inverse[axis];
            enter = std::max(enter, std::min(t0, t1));
            exit = std::min(exit, std::max(t0, t1));
        }
        return enter <= exit;
    };
    std::uint32_t stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node& node = nodes_[stack[--top]];
        if (!meets(node)) continue;
        if (node.count == 0) {
            stack[top++] = node.first;
            stack[top++] = node.right;
            continue;
        }
        for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
            const std::uint32_t t = order_[i];
            // Watertight (Woop et al. 2013): each edge function is computed from the two
            // corners of its edge alone, so a triangle sharing the edge gets exactly its
            // negation, and no ray passes between two triangles. Both orientations count.
            // Exact negation needs each product rounded on its own: this file is compiled
            // without floating-point contraction (no fused multiply-add; render/CMakeLists.txt).
            const glm::dvec3 a = ray.vertex(a_[t], origin);
            const glm::dvec3 b = ray.vertex(b_[t], origin);
            const glm::dvec3 c = ray.vertex(c_[t], origin);
            const double u = c.x * b.y - c.y * b.x; // edge b -> c
            const double v = a.x * c.y - a.y * c.x; // edge c -> a
            const double w = b.x * a.y - b.y * a.x; // edge a -> b
            if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) continue;
            const double det = u + v + w;
            if (det == 0.0) continue; // the ray lies in the triangle's plane
            // A crossing on an edge or a corner shared by several triangles counts once (the
            // top-left rule of rasterization: a GPU draws such a pixel once), so that parity
            // decides inside and outside as the depth layers do.
            const double facing = det > 0.0 ? 1.0 : -1.0;
            const auto edge = [&](const glm::dvec3& from, const glm::dvec3& to) {
                return facing * glm::dvec2(to.x - from.x, to.y - from.y);
            };
            if ((u == 0.0 && !ownsEdge(edge(b, c))) || (v == 0.0 && !ownsEdge(edge(c, a))) ||
                (w == 0.0 && !ownsEdge(edge(a, b))))
                continue;
            const double hit = (u * a.z + v * b.z + w * c.z) / det;
            if (hit >= tMin && hit <= tMax)
                crossings.push_back(
                    {hit, glm::normalize(glm::cross(b_[t] - a_[t], c_[t] - a_[t])), t});
        }
    }
    std::sort(crossings.begin(), crossings.end(),
              [](const Hit& a, const Hit& b) { return a.t < b.t; });
}

bool RayMeshIntersector::contains(const glm::dvec3& point) const
{
    std::vector<double> crossings;
    // An irrational-ish direction avoids grazing edges and vertices of axis-aligned meshes.
    intersect(point, glm::normalize(glm::dvec3(1.0, 0.000123456789, 0.000987654321)), 0.0,
              std::numeric_limits<double>::infinity(), crossings);
    return crossings.size() % 2 == 1;
}

} // namespace volclip::render
