#pragma once

#include "volclip/io/Mesh.h"

#include <cstddef>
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

/// Pairs of triangles that cross or touch each other without sharing a corner: where a surface
/// passes through itself (a pial surface's folds may). Triangles are binned on a uniform grid
/// and the pairs of a cell tested by the separating axis theorem (13 axes: both normals, the 9
/// cross products of their edges, and the in-plane edge normals for coplanar pairs). Counts at
/// most `limit` pairs.
std::size_t countSelfIntersections(const io::Mesh& mesh, std::size_t limit = 1000000);

/// Throw volclip::Error naming `name` and what is wrong when the mesh is not closed and
/// 2-manifold (the depth and voxel clip techniques need an inside).
void requireClosedManifold(const io::Mesh& mesh, const std::string& name);

/// Quadric decimation (OpenMesh) keeping about `keepFraction` of the triangles, without
/// opening the mesh. keepFraction >= 1 returns the mesh as it is.
io::Mesh decimateMesh(const io::Mesh& mesh, double keepFraction);

} // namespace volclip::segmentation
