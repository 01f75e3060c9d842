#pragma once

#include "volclip/io/Mesh.h"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace volclip::segmentation {

struct MeshReport {
    std::size_t vertices = 0;
    std::size_t triangles = 0;
    /// Every edge has exactly two triangles.
    bool closed = false;
    /// No edge with more than two triangles and every vertex a single fan.
    bool manifold = false;
    /// The signed volume is positive (triangles counter-clockwise seen from outside).
    bool outward = false;
    int components = 0;
    /// Enclosed volume in mm^3 (absolute value of the signed volume).
    double volumeMm3 = 0.0;
    /// What makes a mesh not closed or not manifold: edges with one triangle, edges with more
    /// than two, vertices where separate sheets touch, triangles with a repeated corner.
    std::size_t boundaryEdges = 0;
    std::size_t nonManifoldEdges = 0;
    std::size_t nonManifoldVertices = 0;
    std::size_t degenerateTriangles = 0;
};

MeshReport checkMesh(const io::Mesh& mesh);

/// What countSelfIntersections may do before it gives a surface up as too dense to check. The
/// defaults keep any input of up to 2 million triangles (stacked in a few grid cells, copies of
/// one face, a triangle whose box covers the whole grid, every pair tested in full) under 1.5 s
/// on one core, and are at least three times what honest surfaces use (an icosphere of
/// fsaverage's 327 680 triangles, meshes of label maps of up to 500 000: docs/robustness.md).
struct SelfIntersectionBudget {
    /// Grid cell entries: a triangle counts once for each cell its bounding box touches.
    std::uint64_t cellEntries = 8'000'000;
    /// Pairs of triangles that share a grid cell, each looked at (boxes, shared corners).
    std::uint64_t candidatePairs = 100'000'000;
    /// Pairs put through the separating axis test (boxes that overlap, no shared corner).
    std::uint64_t exactTests = 4'000'000;
};

/// What countSelfIntersections found.
struct SelfIntersections {
    /// Every candidate pair was tested. false when the budget would be or was exceeded first
    /// (or the mesh has corners that are not vertices, or are not finite): `pairs` then means
    /// nothing and `whyNotChecked` says why, e.g. "too dense: 499999500000 pairs of triangles
    /// share a grid cell, more than the 100000000 looked at".
    bool checked = false;
    std::size_t pairs = 0;
    std::string whyNotChecked;
    /// The work done, against the budget's bounds (the last one reached when too dense).
    std::uint64_t cellEntries = 0;
    std::uint64_t candidatePairs = 0;
    std::uint64_t exactTests = 0;
};

/// Pairs of triangles that cross or touch each other without sharing a corner: where a surface
/// passes through itself (a pial surface's folds may). Triangles are binned on a uniform grid
/// (cells about twice a triangle's size) and the pairs of a cell tested by the separating axis
/// theorem (13 axes: both normals, the 9 cross products of their edges, and the in-plane edge
/// normals for coplanar pairs); each pair is tested in one cell only. The work is bounded by
/// `budget`: past it the answer is "not checked", never a partial count.
SelfIntersections countSelfIntersections(const io::Mesh& mesh,
                                         const SelfIntersectionBudget& budget = {});

/// Throw volclip::Error naming `name` and what is wrong when the mesh is not closed and
/// 2-manifold (the depth and voxel clip techniques need an inside).
void requireClosedManifold(const io::Mesh& mesh, const std::string& name);

/// Quadric decimation (OpenMesh) keeping about `keepFraction` of the triangles, without
/// opening the mesh. keepFraction >= 1 returns the mesh as it is. `progress`, if given, is
/// called every few thousand collapses with the fraction done (0..1, increasing); what it
/// throws stops the decimation (at a consistent state of OpenMesh's) and is thrown from here.
io::Mesh decimateMesh(const io::Mesh& mesh, double keepFraction,
                      const std::function<void(double fraction)>& progress = {});

} // namespace volclip::segmentation
