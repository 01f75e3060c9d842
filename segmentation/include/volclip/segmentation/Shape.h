#pragma once

#include "volclip/io/Grid.h"
#include "volclip/io/Mesh.h"
#include "volclip/segmentation/ClipField.h"

#include <glm/glm.hpp>

#include <string>

namespace volclip::segmentation {

/// An analytic clip object in world mm.
struct Shape {
    enum class Kind { Sphere, Box, Cylinder };
    Kind kind = Kind::Sphere;
    glm::dvec3 centre{0.0}; // sphere, cylinder
    double radiusMm = 1.0;  // sphere, cylinder
    glm::dvec3 boxMin{0.0}; // box
    glm::dvec3 boxMax{1.0}; // box
    int axis = 2;           // cylinder axis: 0 x, 1 y, 2 z; the cylinder spans the whole scene
    double halfLengthMm = 1e4;
    bool operator==(const Shape&) const = default;

    /// "sphere:CX,CY,CZ,R", "box:X0,Y0,Z0,X1,Y1,Z1", "cylinder:CX,CY,CZ,R,AXIS" (AXIS x|y|z);
    /// throws volclip::Error naming `flag` when malformed.
    static Shape parse(const std::string& text, const std::string& flag = "--clip-shape");
    /// The text parse reads back ("sphere:0,0,20,40"), with 9 significant digits.
    std::string text() const;

    /// Exact signed distance in mm, negative inside.
    double signedDistanceMm(const glm::dvec3& world) const;
    /// A closed, outward mesh of the shape; `segments` around curved parts. A cylinder is capped
    /// at +-halfLengthMm along its axis.
    io::Mesh mesh(int segments = 64) const;
};

DistanceField distanceFromShape(const Shape& shape, const io::Grid& grid, float bandMm);

} // namespace volclip::segmentation
