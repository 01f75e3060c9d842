#include "volclip/segmentation/MeshCheck.h"

#include "volclip/io/QuietOpenMesh.h"
#include "volclip/core/Error.h"

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#include <OpenMesh/Tools/Decimater/Observer.hh>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <exception>
#include <functional>
#include <limits>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

namespace volclip::segmentation {

namespace {

using OmMesh = OpenMesh::TriMesh_ArrayKernelT<>;

class UnionFind {
public:
    explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }

    std::uint32_t find(std::uint32_t x)
    {
        while (parent_[x] != x) {
            parent_[x] = parent_[parent_[x]];
            x = parent_[x];
        }
        return x;
    }
    void join(std::uint32_t a, std::uint32_t b) { parent_[find(a)] = find(b); }

private:
    std::vector<std::uint32_t> parent_;
};

/// Everything checkMesh and requireClosedManifold need, counted once.
struct Topology {
    std::size_t boundaryEdges = 0;       // one triangle
    std::size_t nonManifoldEdges = 0;    // three or more triangles
    std::size_t nonManifoldVertices = 0; // incident triangles form more than one fan
    std::size_t degenerateTriangles = 0; // a repeated corner
    int components = 0;
    double signedVolumeMm3 = 0.0;
};

bool isDegenerate(const glm::uvec3& t)
{
    return t.x == t.y || t.y == t.z || t.z == t.x;
}

void countEdges(const io::Mesh& mesh, Topology& topology)
{
    std::vector<std::uint64_t> edges;
    edges.reserve(3 * mesh.triangles.size());
    for (const glm::uvec3& t : mesh.triangles) {
        if (isDegenerate(t)) continue;
        for (int i = 0; i < 3; ++i) {
            const std::uint64_t a = t[i];
            const std::uint64_t b = t[(i + 1) % 3];
            edges.push_back(std::min(a, b) << 32 | std::max(a, b));
        }
    }
    // Sorting puts the triangles of one undirected edge side by side: a run's length is the
    // number of triangles at that edge.
    std::sort(edges.begin(), edges.end());
    for (std::size_t begin = 0; begin < edges.size();) {
        std::size_t end = begin + 1;
        while (end < edges.size() && edges[end] == edges[begin]) ++end;
        if (end - begin == 1) ++topology.boundaryEdges;
        if (end - begin > 2) ++topology.nonManifoldEdges;
        begin = end;
    }
}

/// A vertex is a 2-manifold point when the triangles around it are one fan: joined through
/// the edges they share at that vertex. Two cones touching at their tips (a bow tie) are two.
void countFans(const io::Mesh& mesh, Topology& topology)
{
    const std::size_t n = mesh.positions.size();
    std::vector<std::uint32_t> start(n + 1, 0);
    for (const glm::uvec3& t : mesh.triangles) {
        if (isDegenerate(t)) continue;
        for (int i = 0; i < 3; ++i) ++start[t[i] + 1];
    }
    std::partial_sum(start.begin(), start.end(), start.begin());
    // For each vertex, the opposite edge (the other two corners) of each incident triangle.
    std::vector<glm::uvec2> links(start[n]);
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (const glm::uvec3& t : mesh.triangles) {
        if (isDegenerate(t)) continue;
        for (int i = 0; i < 3; ++i) links[fill[t[i]]++] = {t[(i + 1) % 3], t[(i + 2) % 3]};
    }

    std::vector<std::uint32_t> ring;
    for (std::size_t v = 0; v < n; ++v) {
        if (start[v] == start[v + 1]) continue;
        ring.clear();
        for (std::uint32_t l = start[v]; l < start[v + 1]; ++l) {
            ring.push_back(links[l].x);
            ring.push_back(links[l].y);
        }
        std::sort(ring.begin(), ring.end());
        ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
        const auto local = [&](std::uint32_t u) {
            return std::uint32_t(std::lower_bound(ring.begin(), ring.end(), u) - ring.begin());
        };
        UnionFind fans(ring.size());
        for (std::uint32_t l = start[v]; l < start[v + 1]; ++l)
            fans.join(local(links[l].x), local(links[l].y));
        std::size_t roots = 0;
        for (std::uint32_t u = 0; u < ring.size(); ++u) roots += fans.find(u) == u ? 1 : 0;
        if (roots > 1) ++topology.nonManifoldVertices;
    }
}

Topology topologyOf(const io::Mesh& mesh)
{
    Topology topology;
    for (const glm::uvec3& t : mesh.triangles) {
        VOLCLIP_CHECK(t.x < mesh.positions.size() && t.y < mesh.positions.size() &&
                      t.z < mesh.positions.size());
        if (isDegenerate(t)) ++topology.degenerateTriangles;
    }
    countEdges(mesh, topology);
    countFans(mesh, topology);

    UnionFind parts(mesh.positions.size());
    std::vector<bool> used(mesh.positions.size(), false);
    double volume = 0.0;
    for (const glm::uvec3& t : mesh.triangles) {
        parts.join(t.x, t.y);
        parts.join(t.y, t.z);
        used[t.x] = used[t.y] = used[t.z] = true;
        // Tetrahedra from the origin; summed in double so that big meshes far from the origin
        // keep their digits.
        const glm::dvec3 a(mesh.positions[t.x]);
        const glm::dvec3 b(mesh.positions[t.y]);
        const glm::dvec3 c(mesh.positions[t.z]);
        volume += glm::dot(a, glm::cross(b, c));
    }
    topology.signedVolumeMm3 = volume / 6.0;
    // Vertices no triangle uses are not a part of the surface.
    for (std::uint32_t v = 0; v < mesh.positions.size(); ++v)
        if (used[v] && parts.find(v) == v) ++topology.components;
    return topology;
}

} // namespace

namespace {

using Triangle = std::array<glm::dvec3, 3>;

/// Whether the projections of the two triangles on `axis` overlap (closed intervals, `slack`
/// wide); a zero axis separates nothing.
bool overlapOn(const glm::dvec3& axis, const Triangle& a, const Triangle& b, double slack)
{
    if (glm::dot(axis, axis) < 1e-24) return true;
    double aLow = glm::dot(axis, a[0]), aHigh = aLow, bLow = glm::dot(axis, b[0]), bHigh = bLow;
    for (int i = 1; i < 3; ++i) {
        const double pa = glm::dot(axis, a[std::size_t(i)]), pb = glm::dot(axis, b[std::size_t(i)]);
        aLow = std::min(aLow, pa);
        aHigh = std::max(aHigh, pa);
        bLow = std::min(bLow, pb);
        bHigh = std::max(bHigh, pb);
    }
    const double scale = slack * std::sqrt(glm::dot(axis, axis));
    return aLow <= bHigh + scale && bLow <= aHigh + scale;
}

/// The separating axis theorem for two triangles (Gottschalk, Lin and Manocha, OBBTree,
/// SIGGRAPH 1996, for the axes of convex polyhedra): they meet unless one axis separates them.
bool trianglesMeet(const Triangle& a, const Triangle& b, double slack)
{
    const std::array<glm::dvec3, 3> ea{a[1] - a[0], a[2] - a[1], a[0] - a[2]};
    const std::array<glm::dvec3, 3> eb{b[1] - b[0], b[2] - b[1], b[0] - b[2]};
    const glm::dvec3 na = glm::cross(ea[0], ea[1]), nb = glm::cross(eb[0], eb[1]);
    if (!overlapOn(na, a, b, slack) || !overlapOn(nb, a, b, slack)) return false;
    for (const glm::dvec3& u : ea)
        for (const glm::dvec3& v : eb)
            if (!overlapOn(glm::cross(u, v), a, b, slack)) return false;
    // Coplanar pairs: the edges' normals in the plane.
    for (const glm::dvec3& u : ea)
        if (!overlapOn(glm::cross(na, u), a, b, slack)) return false;
    for (const glm::dvec3& v : eb)
        if (!overlapOn(glm::cross(nb, v), a, b, slack)) return false;
    return true;
}

} // namespace

namespace {

/// A grid cell's place: 10 bits an axis (at most 1024 cells along each).
using CellKey = std::uint32_t;
constexpr int kCellBits = 10;
constexpr int kMaxCell = (1 << kCellBits) - 1;

CellKey cellKey(const glm::ivec3& cell)
{
    return CellKey(cell.x) | CellKey(cell.y) << kCellBits | CellKey(cell.z) << 2 * kCellBits;
}

/// Stable sort of the (cell << 32 | triangle) entries by cell: two counting passes of 15 bits
/// (linear, where std::sort of millions of entries would be most of the time spent).
void sortByCell(std::vector<std::uint64_t>& entries)
{
    std::vector<std::uint64_t> other(entries.size());
    constexpr int kDigitBits = 15;
    std::vector<std::size_t> start(std::size_t(1) << kDigitBits);
    for (int pass = 0; pass < 2; ++pass) {
        const int shift = 32 + pass * kDigitBits;
        const auto digit = [&](std::uint64_t e) {
            return std::size_t(e >> shift) & ((std::size_t(1) << kDigitBits) - 1);
        };
        std::fill(start.begin(), start.end(), 0);
        for (const std::uint64_t e : entries) ++start[digit(e)];
        std::size_t sum = 0;
        for (std::size_t& s : start) sum += std::exchange(s, sum);
        for (const std::uint64_t e : entries) other[start[digit(e)]++] = e;
        entries.swap(other);
    }
}

SelfIntersections notChecked(SelfIntersections work, const std::string& why)
{
    work.checked = false;
    work.pairs = 0;
    work.whyNotChecked = why;
    return work;
}

} // namespace

SelfIntersections countSelfIntersections(const io::Mesh& mesh, const SelfIntersectionBudget& budget)
{
    SelfIntersections result;
    result.checked = true;
    const std::size_t count = mesh.triangles.size();
    if (count < 2) return result;
    // Every triangle takes at least one cell entry: a mesh over the budget is refused before
    // anything is allocated for it.
    if (count > budget.cellEntries)
        return notChecked(result,
                          "too dense: " + std::to_string(count) + " triangles, more than the " +
                              std::to_string(budget.cellEntries) + " grid cell entries made");

    // Boxes widened by half the slack on each side: two boxes that overlap then are two
    // triangles within the slack of each other, and the cell of the larger of their low corners
    // is a cell both lie in (the one cell their pair is tested in).
    std::vector<glm::dvec3> lows(count), highs(count);
    double meanSide = 0.0;
    glm::dvec3 low(std::numeric_limits<double>::infinity()), high = -low;
    for (std::size_t t = 0; t < count; ++t) {
        glm::dvec3 corners[3];
        for (int i = 0; i < 3; ++i) {
            const std::uint32_t v = mesh.triangles[t][i];
            if (v >= mesh.positions.size())
                return notChecked(result, "triangle " + std::to_string(t) + " names vertex " +
                                              std::to_string(v) + ", which is not there");
            corners[i] = glm::dvec3(mesh.positions[v]);
        }
        lows[t] = glm::min(glm::min(corners[0], corners[1]), corners[2]);
        highs[t] = glm::max(glm::max(corners[0], corners[1]), corners[2]);
        const glm::dvec3 side = highs[t] - lows[t];
        meanSide += std::max(side.x, std::max(side.y, side.z));
        low = glm::min(low, lows[t]);
        high = glm::max(high, highs[t]);
    }
    meanSide /= double(count);
    const double extent = std::max(high.x - low.x, std::max(high.y - low.y, high.z - low.z));
    if (!std::isfinite(extent)) return notChecked(result, "vertices that are not finite");
    // Touching within a millionth of the surface's size counts as meeting.
    const double slack = 1e-6 * extent;
    for (std::size_t t = 0; t < count; ++t) {
        lows[t] -= 0.5 * slack;
        highs[t] += 0.5 * slack;
    }
    // Cells about twice a triangle's size, at most 1024 along an axis (one cell when every
    // corner is the same point).
    const double cell = extent > 0.0 ? std::max(2.0 * meanSide, extent / 1024.0) : 1.0;
    const auto cellOf = [&](const glm::dvec3& p) {
        return glm::ivec3(glm::clamp(glm::floor((p - low) / cell), glm::dvec3(0.0),
                                     glm::dvec3(double(kMaxCell))));
    };

    std::uint64_t entryCount = 0;
    std::vector<glm::u16vec3> firstCell(count);
    for (std::size_t t = 0; t < count; ++t) {
        const glm::ivec3 from = cellOf(lows[t]), to = cellOf(highs[t]);
        firstCell[t] = glm::u16vec3(from);
        entryCount += std::uint64_t(to.x - from.x + 1) * std::uint64_t(to.y - from.y + 1) *
                      std::uint64_t(to.z - from.z + 1);
    }
    result.cellEntries = entryCount;
    if (entryCount > budget.cellEntries)
        return notChecked(result, "too dense: the triangles' boxes cover " +
                                      std::to_string(entryCount) + " grid cells, more than the " +
                                      std::to_string(budget.cellEntries) + " entries made");
    std::vector<std::uint64_t> entries;
    entries.reserve(std::size_t(entryCount));
    for (std::size_t t = 0; t < count; ++t) {
        const glm::ivec3 from(firstCell[t]), to = cellOf(highs[t]);
        for (int z = from.z; z <= to.z; ++z)
            for (int y = from.y; y <= to.y; ++y)
                for (int x = from.x; x <= to.x; ++x)
                    entries.push_back(std::uint64_t(cellKey({x, y, z})) << 32 | t);
    }
    sortByCell(entries);

    // The pairs there are to look at, counted before any is.
    std::uint64_t candidates = 0;
    for (std::size_t begin = 0; begin < entries.size();) {
        std::size_t end = begin + 1;
        while (end < entries.size() && entries[end] >> 32 == entries[begin] >> 32) ++end;
        const std::uint64_t k = end - begin;
        candidates += k * (k - 1) / 2;
        begin = end;
    }
    result.candidatePairs = candidates;
    if (candidates > budget.candidatePairs)
        return notChecked(result, "too dense: " + std::to_string(candidates) +
                                      " pairs of triangles share a grid cell, more than the " +
                                      std::to_string(budget.candidatePairs) + " looked at");

    // A cell's triangles side by side, so that its pairs are read from one small array.
    struct Member {
        glm::dvec3 low, high;
        glm::u16vec3 firstCell;
        glm::uvec3 corners;
        std::uint32_t index;
    };
    std::vector<Member> members;
    for (std::size_t begin = 0; begin < entries.size();) {
        const auto key = CellKey(entries[begin] >> 32);
        const glm::u16vec3 here(key & kMaxCell, key >> kCellBits & kMaxCell,
                                key >> 2 * kCellBits & kMaxCell);
        members.clear();
        std::size_t end = begin;
        for (; end < entries.size() && CellKey(entries[end] >> 32) == key; ++end) {
            const auto t = std::uint32_t(entries[end]);
            members.push_back({lows[t], highs[t], firstCell[t], mesh.triangles[t], t});
        }
        begin = end;
        for (std::size_t i = 0; i < members.size(); ++i) {
            const Member& a = members[i];
            for (std::size_t j = i + 1; j < members.size(); ++j) {
                const Member& b = members[j];
                if (glm::any(glm::lessThan(a.high, b.low)) ||
                    glm::any(glm::lessThan(b.high, a.low)))
                    continue;
                // Tested in the cell of the larger low corner only: once, whatever the number
                // of cells the two share.
                if (glm::max(a.firstCell, b.firstCell) != here) continue;
                bool sharesCorner = false;
                for (int k = 0; k < 3; ++k)
                    for (int l = 0; l < 3; ++l)
                        sharesCorner = sharesCorner || a.corners[k] == b.corners[l];
                if (sharesCorner) continue;
                if (++result.exactTests > budget.exactTests)
                    return notChecked(
                        result, "too dense: more than " + std::to_string(budget.exactTests) +
                                    " pairs of triangles close enough to need the exact test");
                const auto corners = [&](const glm::uvec3& c) {
                    return Triangle{glm::dvec3(mesh.positions[c.x]),
                                    glm::dvec3(mesh.positions[c.y]),
                                    glm::dvec3(mesh.positions[c.z])};
                };
                if (trianglesMeet(corners(a.corners), corners(b.corners), slack)) ++result.pairs;
            }
        }
    }
    return result;
}

MeshReport checkMesh(const io::Mesh& mesh)
{
    const Topology topology = topologyOf(mesh);
    MeshReport report;
    report.vertices = mesh.positions.size();
    report.triangles = mesh.triangles.size();
    const bool any = !mesh.triangles.empty();
    report.closed = any && topology.boundaryEdges == 0 && topology.nonManifoldEdges == 0 &&
                    topology.degenerateTriangles == 0;
    report.manifold = any && topology.nonManifoldEdges == 0 && topology.nonManifoldVertices == 0 &&
                      topology.degenerateTriangles == 0;
    report.outward = topology.signedVolumeMm3 > 0.0;
    report.components = topology.components;
    report.volumeMm3 = std::abs(topology.signedVolumeMm3);
    report.boundaryEdges = topology.boundaryEdges;
    report.nonManifoldEdges = topology.nonManifoldEdges;
    report.nonManifoldVertices = topology.nonManifoldVertices;
    report.degenerateTriangles = topology.degenerateTriangles;
    return report;
}

void requireClosedManifold(const io::Mesh& mesh, const std::string& name)
{
    if (mesh.triangles.empty()) throw Error(name + ": mesh has no triangles");
    const Topology topology = topologyOf(mesh);
    if (topology.boundaryEdges > 0)
        throw Error(name + ": mesh is not closed (" + std::to_string(topology.boundaryEdges) +
                    " boundary edges)");
    if (topology.nonManifoldEdges > 0 || topology.nonManifoldVertices > 0 ||
        topology.degenerateTriangles > 0)
        throw Error(
            name + ": mesh is not 2-manifold (" + std::to_string(topology.nonManifoldEdges) +
            " edges with more than two triangles, " + std::to_string(topology.nonManifoldVertices) +
            " vertices where separate sheets touch, " +
            std::to_string(topology.degenerateTriangles) + " degenerate triangles)");
}

namespace {

/// The decimater's progress as a fraction of the collapses it has to make; an exception of the
/// callback asks the decimater to stop (OpenMesh's code is not left by an exception) and is
/// kept, to be thrown once it has.
class DecimationProgress : public OpenMesh::Decimater::Observer {
public:
    DecimationProgress(const std::function<void(double)>& report, std::size_t collapses)
        : Observer(2048), report_(report), collapses_(std::max<std::size_t>(1, collapses))
    {
    }

    void notify(std::size_t step) override
    {
        if (error_) return;
        try {
            report_(std::min(1.0, double(step) / double(collapses_)));
        } catch (...) {
            error_ = std::current_exception();
        }
    }

    bool abort() const override { return error_ != nullptr; }

    void rethrow() const
    {
        if (error_) std::rethrow_exception(error_);
    }

private:
    const std::function<void(double)>& report_;
    std::size_t collapses_;
    std::exception_ptr error_;
};

} // namespace

io::Mesh decimateMesh(const io::Mesh& mesh, double keepFraction,
                      const std::function<void(double fraction)>& progress)
{
    VOLCLIP_CHECK(keepFraction > 0.0);
    if (keepFraction >= 1.0 || mesh.triangles.empty()) return mesh;

    const io::QuietOpenMesh quiet;
    OmMesh om;
    om.reserve(mesh.positions.size(), 3 * mesh.triangles.size(), mesh.triangles.size());
    for (const glm::vec3& p : mesh.positions) om.add_vertex(OmMesh::Point(p.x, p.y, p.z));
    for (const glm::uvec3& t : mesh.triangles) {
        const auto face =
            om.add_face(OmMesh::VertexHandle(int(t.x)), OmMesh::VertexHandle(int(t.y)),
                        OmMesh::VertexHandle(int(t.z)));
        // Collapsing edges needs a halfedge structure, which only a 2-manifold mesh has.
        if (!face.is_valid()) throw Error("cannot decimate a mesh that is not 2-manifold");
    }
    if (progress) progress(0.0);
    // The normal flipping module compares face normals before and after each collapse.
    om.request_face_normals();
    om.update_face_normals();

    using Decimater = OpenMesh::Decimater::DecimaterT<OmMesh>;
    Decimater decimater(om);
    OpenMesh::Decimater::ModQuadricT<OmMesh>::Handle quadric;
    OpenMesh::Decimater::ModNormalFlippingT<OmMesh>::Handle normalFlipping;
    decimater.add(quadric);
    // A flipped triangle would fold the surface through itself and spoil the inside test.
    decimater.add(normalFlipping);
    decimater.initialize();
    if (progress) progress(0.0);
    const auto targetTriangles = std::max<std::size_t>(
        4, std::size_t(std::lround(keepFraction * double(mesh.triangles.size()))));
    // A collapse of a closed mesh removes two triangles.
    const std::size_t collapses =
        mesh.triangles.size() > targetTriangles ? (mesh.triangles.size() - targetTriangles) / 2 : 0;
    DecimationProgress observer(progress, collapses);
    if (progress) decimater.set_observer(&observer);
    decimater.decimate_to_faces(0, targetTriangles);
    decimater.set_observer(nullptr);
    observer.rethrow();
    om.garbage_collection();

    io::Mesh result;
    result.positions.reserve(om.n_vertices());
    for (const auto vh : om.vertices()) {
        const OmMesh::Point& p = om.point(vh);
        result.positions.emplace_back(p[0], p[1], p[2]);
    }
    result.triangles.reserve(om.n_faces());
    for (const auto fh : om.faces()) {
        auto corner = om.cfv_begin(fh);
        glm::uvec3 t;
        for (int i = 0; i < 3; ++i, ++corner) t[i] = unsigned(corner->idx());
        result.triangles.push_back(t);
    }
    return result;
}

} // namespace volclip::segmentation
