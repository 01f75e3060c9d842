#pragma once

#include "volclip/render/Camera.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <optional>

namespace volclip::test {

/// A pinhole camera written from what OrbitCamera's parameters mean, sharing no code with the
/// renderer: the oracle for where a world point appears in a picture and which world ray a
/// pixel sees.
///   - At azimuth 0 and elevation 0 the eye looks at `target` from `front` (by default the
///     patient's front, +Y in RAS), with `viewUp` (by default superior, +Z) up.
///   - Azimuth turns the eye about viewUp, towards viewUp x front (the patient's left, -X, by
///     default); elevation raises it towards viewUp.
///   - The vertical view angle is `viewAngleDeg`; zoom z magnifies the picture z times (the
///     tangent of the half angle divided by z). The horizontal extent follows the aspect ratio.
///   - Pixel (x, y) counts columns from the left and rows from the top; its centre is at
///     (x + 0.5, y + 0.5).
struct Pinhole {
    glm::dvec3 eye{0.0};
    glm::dvec3 forward{0.0, -1.0, 0.0};
    glm::dvec3 right{-1.0, 0.0, 0.0};
    glm::dvec3 up{0.0, 0.0, 1.0};
    double tanHalfHeight = 1.0;
    int width = 1;
    int height = 1;

    static Pinhole of(const render::OrbitCamera& camera, glm::ivec2 size)
    {
        const glm::dvec3 axis = glm::normalize(camera.viewUp);
        const glm::dvec3 front = glm::normalize(camera.front - glm::dot(camera.front, axis) * axis);
        const glm::dvec3 towardsLeft = glm::cross(axis, front);
        const double azimuth = camera.azimuthDeg * M_PI / 180.0;
        const double elevation = camera.elevationDeg * M_PI / 180.0;
        const glm::dvec3 toEye =
            std::cos(elevation) * (std::cos(azimuth) * front + std::sin(azimuth) * towardsLeft) +
            std::sin(elevation) * axis;
        Pinhole p;
        p.eye = camera.target + camera.distanceMm * toEye;
        p.forward = -toEye;
        p.right = glm::normalize(glm::cross(p.forward, axis)); // elevation must not be +-90
        p.up = glm::cross(p.right, p.forward);
        p.tanHalfHeight = std::tan(0.5 * camera.viewAngleDeg * M_PI / 180.0) / camera.zoom;
        p.width = size.x;
        p.height = size.y;
        return p;
    }

    double aspect() const { return double(width) / double(height); }

    /// Where a world point appears: continuous pixel coordinates (a pixel's centre at +0.5).
    glm::dvec2 project(const glm::dvec3& world) const
    {
        const glm::dvec3 d = world - eye;
        const double depth = glm::dot(d, forward);
        const double ndcX = glm::dot(d, right) / depth / (tanHalfHeight * aspect());
        const double ndcY = glm::dot(d, up) / depth / tanHalfHeight;
        return {(ndcX + 1.0) * 0.5 * width, (1.0 - ndcY) * 0.5 * height};
    }

    /// The unit direction (world mm) of the ray through the centre of pixel (x, y).
    glm::dvec3 direction(int x, int y) const
    {
        const double ndcX = (x + 0.5) / width * 2.0 - 1.0;
        const double ndcY = 1.0 - (y + 0.5) / height * 2.0;
        return glm::normalize(forward + ndcX * tanHalfHeight * aspect() * right +
                              ndcY * tanHalfHeight * up);
    }
};

/// The stretch [near, far] of the line origin + t * direction inside an axis-aligned box, if any.
struct Interval {
    double near = 0.0;
    double far = 0.0;
    double length() const { return std::max(0.0, far - near); }
};

inline std::optional<Interval> boxInterval(const glm::dvec3& origin, const glm::dvec3& direction,
                                           const glm::dvec3& low, const glm::dvec3& high)
{
    Interval interval{-1e300, 1e300};
    for (int axis = 0; axis < 3; ++axis) {
        if (std::abs(direction[axis]) < 1e-15) {
            if (origin[axis] < low[axis] || origin[axis] > high[axis]) return std::nullopt;
            continue;
        }
        double t0 = (low[axis] - origin[axis]) / direction[axis];
        double t1 = (high[axis] - origin[axis]) / direction[axis];
        if (t0 > t1) std::swap(t0, t1);
        interval.near = std::max(interval.near, t0);
        interval.far = std::min(interval.far, t1);
    }
    if (interval.near >= interval.far) return std::nullopt;
    return interval;
}

/// The same for a sphere; `direction` has unit length.
inline std::optional<Interval> sphereInterval(const glm::dvec3& origin, const glm::dvec3& direction,
                                              const glm::dvec3& centre, double radius)
{
    const glm::dvec3 toOrigin = origin - centre;
    const double b = glm::dot(toOrigin, direction);
    const double c = glm::dot(toOrigin, toOrigin) - radius * radius;
    const double discriminant = b * b - c;
    if (discriminant <= 0.0) return std::nullopt;
    const double root = std::sqrt(discriminant);
    return Interval{-b - root, -b + root};
}

inline Interval intersected(const Interval& a, const Interval& b)
{
    return {std::max(a.near, b.near), std::min(a.far, b.far)};
}

} // namespace volclip::test
