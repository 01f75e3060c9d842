#pragma once

#include "volclip/io/Grid.h"

#include <glm/glm.hpp>

namespace volclip::render {

/// An orbit camera around a target, in world mm (RAS). At azimuth 0 and elevation 0 it looks at
/// the patient from the front (anterior, +Y) with superior (+Z) up, so the patient's left is on
/// the right of the picture. Azimuth turns about viewUp (positive: towards the patient's left),
/// elevation tilts towards viewUp. Zoom z magnifies the picture z times: the tangent of half the
/// view angle is divided by z (vtkCamera::Zoom divides the angle itself, nearly the same for
/// small angles).
struct OrbitCamera {
    glm::dvec3 target{0.0};
    double distanceMm = 500.0;
    double azimuthDeg = 0.0;
    double elevationDeg = 0.0;
    double zoom = 1.0;
    double viewAngleDeg = 30.0;
    glm::dvec3 viewUp{0.0, 0.0, 1.0};
    /// Direction from target to eye at azimuth 0, elevation 0.
    glm::dvec3 front{0.0, 1.0, 0.0};

    /// A camera looking at the centre of `grid` from far enough that its bounding sphere fits.
    static OrbitCamera framing(const io::Grid& grid);

    glm::dvec3 eyeWorld() const;
    /// The view-up vector after elevation, orthogonal to the view direction.
    glm::dvec3 upWorld() const;
    /// Vertical view angle after zoom.
    double effectiveViewAngleDeg() const;
    glm::dmat4 viewFromWorld() const;
    /// OpenGL-style projection (depth -1..1) for an aspect ratio width/height. Near and far
    /// planes enclose a sphere of `sceneRadiusMm` around the target.
    glm::dmat4 clipFromView(double aspect, double sceneRadiusMm) const;
};

/// Radius of the bounding sphere of a grid's box (voxel faces, not centres), in mm.
double boundingRadiusMm(const io::Grid& grid);

} // namespace volclip::render
