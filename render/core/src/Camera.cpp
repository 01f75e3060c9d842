#include "volclip/render/Camera.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

namespace volclip::render {

namespace {

struct Frame {
    glm::dvec3 toEye;
    glm::dvec3 up;
};

Frame orbitFrame(const OrbitCamera& camera)
{
    const glm::dvec3 up0 = glm::normalize(camera.viewUp);
    glm::dvec3 front0 = camera.front - glm::dot(camera.front, up0) * up0;
    front0 = glm::normalize(front0);
    const double azimuth = glm::radians(camera.azimuthDeg);
    const glm::dvec3 side = glm::cross(up0, front0);
    const glm::dvec3 toEye1 = std::cos(azimuth) * front0 + std::sin(azimuth) * side;
    const double elevation = glm::radians(camera.elevationDeg);
    return {std::cos(elevation) * toEye1 + std::sin(elevation) * up0,
            -std::sin(elevation) * toEye1 + std::cos(elevation) * up0};
}

} // namespace

OrbitCamera OrbitCamera::framing(const io::Grid& grid)
{
    OrbitCamera camera;
    camera.target = grid.centreWorld();
    camera.distanceMm = boundingRadiusMm(grid) / std::sin(glm::radians(0.5 * camera.viewAngleDeg));
    return camera;
}

glm::dvec3 OrbitCamera::eyeWorld() const
{
    return target + distanceMm * orbitFrame(*this).toEye;
}

glm::dvec3 OrbitCamera::upWorld() const
{
    return orbitFrame(*this).up;
}

double OrbitCamera::effectiveViewAngleDeg() const
{
    const double halfAngle = glm::radians(0.5 * viewAngleDeg);
    return glm::degrees(2.0 * std::atan(std::tan(halfAngle) / std::max(zoom, 1e-6)));
}

glm::dmat4 OrbitCamera::viewFromWorld() const
{
    return glm::lookAt(eyeWorld(), target, upWorld());
}

glm::dmat4 OrbitCamera::clipFromView(double aspect, double sceneRadiusMm) const
{
    const double nearMm = std::max(distanceMm - sceneRadiusMm, 0.01 * distanceMm);
    const double farMm = distanceMm + sceneRadiusMm;
    return glm::perspective(glm::radians(effectiveViewAngleDeg()), aspect, nearMm, farMm);
}

double boundingRadiusMm(const io::Grid& grid)
{
    const glm::dvec3 centre = grid.centreWorld();
    double radius = 0.0;
    for (int corner = 0; corner < 8; ++corner) {
        const glm::dvec3 voxel{(corner & 1) ? grid.dims.x - 0.5 : -0.5,
                               (corner & 2) ? grid.dims.y - 0.5 : -0.5,
                               (corner & 4) ? grid.dims.z - 0.5 : -0.5};
        const glm::dvec3 world = glm::dvec3(grid.worldFromVoxel * glm::dvec4(voxel, 1.0));
        radius = std::max(radius, glm::length(world - centre));
    }
    return radius;
}

} // namespace volclip::render
