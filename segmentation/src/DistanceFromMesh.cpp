#include "volclip/segmentation/ClipField.h"

#include "volclip/core/ParallelFor.h"
#include "volclip/core/Error.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace volclip::segmentation {

namespace {

/// Slices per work item: small enough to balance two to sixteen cores, large enough that the
/// per-item pass over all triangles stays negligible.
constexpr int kSlicesPerChunk = 4;

/// Column points are moved by this much (in voxels, along irrational directions) when a column's
/// crossings come out odd, i.e. when floating point broke the half-open rule at a vertex. Only
/// voxels within ~1e-4 voxel of the surface can change sides, where the distance is ~0 anyway.
constexpr double kRetryOffsetVoxels = 1e-4;
constexpr int kRetries = 3;

/// A triangle ready for point queries in world mm, with a bounding sphere for early rejection.
struct WorldTriangle {
    glm::dvec3 a, ab, ac;
    double abab = 0.0, abac = 0.0, acac = 0.0;
    glm::dvec3 centre;
    double radius = 0.0;
    bool degenerate = false;
};

double squaredDistanceToSegment(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& ab)
{
    const double length2 = glm::dot(ab, ab);
    const double t = length2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / length2, 0.0, 1.0) : 0.0;
    const glm::dvec3 offset = p - (a + t * ab);
    return glm::dot(offset, offset);
}

/// Squared distance from p to the triangle by its closest point, found by classifying p into the
/// triangle's Voronoi regions (vertex, edge, face) with dot products only, as in Ericson,
/// "Real-Time Collision Detection" (2005) §5.1.5.
double squaredDistanceToTriangle(const glm::dvec3& p, const WorldTriangle& t)
{
    if (t.degenerate) {
        return std::min({squaredDistanceToSegment(p, t.a, t.ab),
                         squaredDistanceToSegment(p, t.a, t.ac),
                         squaredDistanceToSegment(p, t.a + t.ab, t.ac - t.ab)});
    }
    const glm::dvec3 ap = p - t.a;
    const double d1 = glm::dot(t.ab, ap);
    const double d2 = glm::dot(t.ac, ap);
    glm::dvec3 closest;
    if (d1 <= 0.0 && d2 <= 0.0) {
        closest = t.a;
    } else {
        // Projections of p relative to b and c, derived from those relative to a.
        const double d3 = d1 - t.abab, d4 = d2 - t.abac; // (b - a).(p - b), (c - a).(p - b)
        const double d5 = d1 - t.abac, d6 = d2 - t.acac; // (b - a).(p - c), (c - a).(p - c)
        const double vc = d1 * d4 - d3 * d2;
        const double vb = d5 * d2 - d1 * d6;
        const double va = d3 * d6 - d5 * d4;
        if (d3 >= 0.0 && d4 <= d3) {
            closest = t.a + t.ab;
        } else if (d6 >= 0.0 && d5 <= d6) {
            closest = t.a + t.ac;
        } else if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
            closest = t.a + (d1 / (d1 - d3)) * t.ab;
        } else if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
            closest = t.a + (d2 / (d2 - d6)) * t.ac;
        } else if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) {
            const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
            closest = t.a + t.ab + w * (t.ac - t.ab);
        } else {
            const double inverse = 1.0 / (va + vb + vc);
            closest = t.a + (vb * inverse) * t.ab + (vc * inverse) * t.ac;
        }
    }
    const glm::dvec3 offset = p - closest;
    return glm::dot(offset, offset);
}

/// Edge function of p against the directed edge a -> b (positive when p is on its left),
/// evaluated with the two end points in a fixed order: the two triangles sharing an edge then get
/// exactly opposite values, so a point on the edge is never counted twice or not at all.
double edgeFunction(glm::dvec2 a, glm::dvec2 b, const glm::dvec2& p)
{
    const bool swapped = b.x < a.x || (b.x == a.x && b.y < a.y);
    if (swapped) std::swap(a, b);
    const double e = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    return swapped ? -e : e;
}

/// The half-open "top-left" rule of rasterization, i.e. the point pushed by an infinitesimal
/// (-1, -delta): a point on a counter-clockwise edge belongs to the triangle only for edges that
/// go up, or go left when level. Each point of a closed projected mesh is then covered exactly
/// once per sheet, at edges and shared vertices too.
bool edgeOwnsBoundary(const glm::dvec2& from, const glm::dvec2& to)
{
    const glm::dvec2 d = to - from;
    return d.y > 0.0 || (d.y == 0.0 && d.x < 0.0);
}

bool covers(double e, const glm::dvec2& from, const glm::dvec2& to)
{
    return e > 0.0 || (e == 0.0 && edgeOwnsBoundary(from, to));
}

/// Where the line (t, p.x, p.y) in voxel coordinates crosses the triangle whose voxel-space
/// vertices are a, b, c (projected to their y, z); false when it misses.
bool crossing(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec2& p,
              double& t)
{
    const glm::dvec2 a2(a.y, a.z), b2(b.y, b.z), c2(c.y, c.z);
    const double area = (b2.x - a2.x) * (c2.y - a2.y) - (b2.y - a2.y) * (c2.x - a2.x);
    if (area == 0.0) return false; // seen edge-on: its neighbours hold the crossing
    double ea = edgeFunction(b2, c2, p);
    double eb = edgeFunction(c2, a2, p);
    double ec = edgeFunction(a2, b2, p);
    if (area > 0.0) {
        if (!covers(ea, b2, c2) || !covers(eb, c2, a2) || !covers(ec, a2, b2)) return false;
    } else {
        // Clockwise in projection: the counter-clockwise edges run the other way.
        ea = -ea, eb = -eb, ec = -ec;
        if (!covers(ea, c2, b2) || !covers(eb, a2, c2) || !covers(ec, b2, a2)) return false;
    }
    const double sum = ea + eb + ec;
    t = sum > 0.0 ? (ea * a.x + eb * b.x + ec * c.x) / sum : (a.x + b.x + c.x) / 3.0;
    return true;
}

/// Unsigned distances: each triangle visits the voxels within bandMm + its bounding radius of its
/// bounding-sphere centre and lowers their minimum. Work items are z slabs, so no two threads
/// write one voxel.
void unsignedDistances(const io::Mesh& mesh, const std::vector<glm::dvec3>& voxelPositions,
                       const io::Grid& grid, double band, std::vector<float>& distance)
{
    std::vector<WorldTriangle> triangles(mesh.triangles.size());
    std::vector<glm::dvec3> boxLo(triangles.size()), boxHi(triangles.size());
    // A ball of radius r in world maps to voxel extents r * |row of voxelFromWorld| per axis.
    const glm::dmat3 rows = glm::transpose(glm::inverse(glm::dmat3(grid.worldFromVoxel)));
    const glm::dvec3 voxelsPerMm{glm::length(rows[0]), glm::length(rows[1]), glm::length(rows[2])};
    for (std::size_t n = 0; n < triangles.size(); ++n) {
        const glm::uvec3 tri = mesh.triangles[n];
        const glm::dvec3 a(mesh.positions[tri.x]), b(mesh.positions[tri.y]),
            c(mesh.positions[tri.z]);
        WorldTriangle& t = triangles[n];
        t.a = a;
        t.ab = b - a;
        t.ac = c - a;
        t.abab = glm::dot(t.ab, t.ab);
        t.abac = glm::dot(t.ab, t.ac);
        t.acac = glm::dot(t.ac, t.ac);
        const glm::dvec3 normal = glm::cross(t.ab, t.ac);
        const double scale = std::max(glm::dot(t.ab, t.ab), glm::dot(t.ac, t.ac));
        t.degenerate = glm::dot(normal, normal) <= 1e-20 * scale * scale;
        t.centre = (a + b + c) / 3.0;
        t.radius = std::sqrt(
            std::max({glm::dot(a - t.centre, a - t.centre), glm::dot(b - t.centre, b - t.centre),
                      glm::dot(c - t.centre, c - t.centre)}));
        const glm::dvec3 &va = voxelPositions[tri.x], &vb = voxelPositions[tri.y],
                         &vc = voxelPositions[tri.z];
        boxLo[n] = glm::min(va, glm::min(vb, vc)) - band * voxelsPerMm;
        boxHi[n] = glm::max(va, glm::max(vb, vc)) + band * voxelsPerMm;
    }

    const glm::dvec3 origin(grid.worldFromVoxel[3]);
    const glm::dvec3 stepI(grid.worldFromVoxel[0]), stepJ(grid.worldFromVoxel[1]),
        stepK(grid.worldFromVoxel[2]);
    const double stepI2 = glm::dot(stepI, stepI);
    const glm::ivec3 dims = grid.dims;

    parallelForChunks(dims.z, kSlicesPerChunk, [&](int kBegin, int kEnd) {
        for (std::size_t n = 0; n < triangles.size(); ++n) {
            const WorldTriangle& t = triangles[n];
            const int k0 = std::max(kBegin, int(std::ceil(boxLo[n].z)));
            const int k1 = std::min(kEnd - 1, int(std::floor(boxHi[n].z)));
            const int j0 = std::max(0, int(std::ceil(boxLo[n].y)));
            const int j1 = std::min(dims.y - 1, int(std::floor(boxHi[n].y)));
            const int iLo = std::max(0, int(std::ceil(boxLo[n].x)));
            const int iHi = std::min(dims.x - 1, int(std::floor(boxHi[n].x)));
            const double reach = band + t.radius;
            for (int k = k0; k <= k1; ++k) {
                for (int j = j0; j <= j1; ++j) {
                    // Only the stretch of this voxel row inside the reach ball can be in band.
                    const glm::dvec3 rowStart = origin + double(j) * stepJ + double(k) * stepK;
                    const glm::dvec3 w = rowStart - t.centre;
                    const double half = glm::dot(w, stepI) / stepI2;
                    const double disc = half * half - (glm::dot(w, w) - reach * reach) / stepI2;
                    if (disc < 0.0) continue;
                    const double root = std::sqrt(disc);
                    const int i0 = std::max(iLo, int(std::ceil(-half - root)));
                    const int i1 = std::min(iHi, int(std::floor(-half + root)));
                    std::size_t index = grid.index(i0, j, k);
                    for (int i = i0; i <= i1; ++i, ++index) {
                        const glm::dvec3 p = rowStart + double(i) * stepI;
                        const double best = distance[index];
                        const glm::dvec3 toCentre = p - t.centre;
                        const double bound = best + t.radius;
                        if (glm::dot(toCentre, toCentre) >= bound * bound) continue;
                        const double d2 = squaredDistanceToTriangle(p, t);
                        if (d2 < best * best) distance[index] = float(std::sqrt(d2));
                    }
                }
            }
        }
    });
}

/// Inside by ray parity (a closed mesh is crossed an even number of times by every line): each
/// voxel row along i is a line in voxel space, where the affine grid maps triangles to triangles,
/// so the crossings are 2D point-in-triangle tests in (j, k) with t interpolated in i.
void applySigns(const io::Mesh& mesh, const std::vector<glm::dvec3>& voxelPositions,
                const io::Grid& grid, std::vector<float>& distance)
{
    const glm::ivec3 dims = grid.dims;
    const std::size_t columns = std::size_t(dims.y) * std::size_t(dims.z);
    // Bin triangles by the columns their (j, k) footprint holds, widened by more than the retry
    // offset so a moved column point still finds every triangle it can hit.
    constexpr double kMargin = 10.0 * kRetryOffsetVoxels;
    auto footprint = [&](const glm::uvec3& tri, glm::ivec2& lo, glm::ivec2& hi) {
        const glm::dvec3 &a = voxelPositions[tri.x], &b = voxelPositions[tri.y],
                         &c = voxelPositions[tri.z];
        lo.x = std::max(0, int(std::ceil(std::min({a.y, b.y, c.y}) - kMargin)));
        hi.x = std::min(dims.y - 1, int(std::floor(std::max({a.y, b.y, c.y}) + kMargin)));
        lo.y = std::max(0, int(std::ceil(std::min({a.z, b.z, c.z}) - kMargin)));
        hi.y = std::min(dims.z - 1, int(std::floor(std::max({a.z, b.z, c.z}) + kMargin)));
    };
    std::vector<std::size_t> start(columns + 1, 0);
    for (const auto& tri : mesh.triangles) {
        glm::ivec2 lo, hi;
        footprint(tri, lo, hi);
        for (int k = lo.y; k <= hi.y; ++k) {
            for (int j = lo.x; j <= hi.x; ++j) ++start[std::size_t(k) * dims.y + j + 1];
        }
    }
    for (std::size_t c = 0; c < columns; ++c) start[c + 1] += start[c];
    std::vector<unsigned> binned(start[columns]);
    {
        std::vector<std::size_t> fill(start.begin(), start.end() - 1);
        for (std::size_t n = 0; n < mesh.triangles.size(); ++n) {
            glm::ivec2 lo, hi;
            footprint(mesh.triangles[n], lo, hi);
            for (int k = lo.y; k <= hi.y; ++k) {
                for (int j = lo.x; j <= hi.x; ++j) {
                    binned[fill[std::size_t(k) * dims.y + j]++] = unsigned(n);
                }
            }
        }
    }

    parallelForChunks(dims.z, kSlicesPerChunk, [&](int kBegin, int kEnd) {
        std::vector<double> crossings;
        for (int k = kBegin; k < kEnd; ++k) {
            for (int j = 0; j < dims.y; ++j) {
                const std::size_t column = std::size_t(k) * dims.y + j;
                for (int attempt = 0; attempt <= kRetries; ++attempt) {
                    // Irrational directions, so a moved point does not land on another edge.
                    const glm::dvec2 p =
                        glm::dvec2(j, k) + double(attempt) * kRetryOffsetVoxels *
                                               glm::dvec2(std::sqrt(2.0), std::sqrt(3.0));
                    crossings.clear();
                    for (std::size_t b = start[column]; b < start[column + 1]; ++b) {
                        const glm::uvec3 tri = mesh.triangles[binned[b]];
                        double t = 0.0;
                        if (crossing(voxelPositions[tri.x], voxelPositions[tri.y],
                                     voxelPositions[tri.z], p, t)) {
                            crossings.push_back(t);
                        }
                    }
                    if (crossings.size() % 2 == 0) break;
                }
                std::sort(crossings.begin(), crossings.end());
                std::size_t passed = 0;
                std::size_t index = grid.index(0, j, k);
                for (int i = 0; i < dims.x; ++i, ++index) {
                    while (passed < crossings.size() && crossings[passed] < double(i)) ++passed;
                    if (passed % 2 == 1) distance[index] = -distance[index];
                }
            }
        }
    });
}

} // namespace

DistanceField distanceFromMesh(const io::Mesh& mesh, const io::Grid& grid, float bandMm)
{
    VOLCLIP_CHECK(bandMm > 0.0f);
    for (const auto& tri : mesh.triangles) {
        VOLCLIP_CHECK(tri.x < mesh.positions.size() && tri.y < mesh.positions.size() &&
                      tri.z < mesh.positions.size());
    }
    DistanceField field;
    field.grid = grid;
    field.bandMm = bandMm;
    field.distanceMm.assign(grid.voxelCount(), bandMm);
    if (grid.voxelCount() == 0) return field;

    // Every vertex in voxel coordinates once: bounding boxes and the parity test both use them,
    // and shared vertices stay bit-identical across the triangles that share them.
    const glm::dmat4 voxelFromWorld = grid.voxelFromWorld();
    std::vector<glm::dvec3> voxelPositions(mesh.positions.size());
    for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
        voxelPositions[v] =
            glm::dvec3(voxelFromWorld * glm::dvec4(glm::dvec3(mesh.positions[v]), 1.0));
    }
    unsignedDistances(mesh, voxelPositions, grid, bandMm, field.distanceMm);
    applySigns(mesh, voxelPositions, grid, field.distanceMm);
    return field;
}

} // namespace volclip::segmentation
