#include "ClipHandles.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace volclip::app {

namespace {

using Kind = segmentation::Shape::Kind;

glm::dvec3 transformed(const glm::dmat4& m, const glm::dvec3& p)
{
    return glm::dvec3(m * glm::dvec4(p, 1.0));
}

/// The uniform scale of the clip transform (it turns and scales by one factor).
double uniformScale(const glm::dmat4& worldFromObject)
{
    return std::cbrt(std::abs(glm::determinant(glm::dmat3(worldFromObject))));
}

double distanceToSegment(glm::dvec2 p, glm::dvec2 a, glm::dvec2 b)
{
    const glm::dvec2 ab = b - a;
    const double length2 = glm::dot(ab, ab);
    const double t = length2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / length2, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + t * ab));
}

/// The corners of a box face in order around it: the face at boxMin[axis] (max false) or
/// boxMax[axis].
std::array<glm::dvec3, 4> faceCorners(const segmentation::Shape& box, int axis, bool max)
{
    const int b = (axis + 1) % 3, c = (axis + 2) % 3;
    std::array<glm::dvec3, 4> corners;
    for (int i = 0; i < 4; ++i) {
        glm::dvec3 p;
        p[axis] = max ? box.boxMax[axis] : box.boxMin[axis];
        p[b] = (i == 1 || i == 2) ? box.boxMax[b] : box.boxMin[b];
        p[c] = (i >= 2) ? box.boxMax[c] : box.boxMin[c];
        corners[std::size_t(i)] = p;
    }
    return corners;
}

} // namespace

std::vector<SliceMark> sliceMarks(const ClipGeometry& geometry, const SliceProjection& slice,
                                  glm::dvec2 windowMin, glm::dvec2 windowMax)
{
    std::vector<SliceMark> marks;
    const glm::dmat4& m = geometry.worldFromObject;
    for (const auto& [index, shape] : geometry.shapes) {
        if (shape.kind == Kind::Box) {
            bool cut = false;
            for (int axis = 0; axis < 3; ++axis)
                for (int side = 0; side < 2; ++side) {
                    // The face's quad cut by the slice plane: the points where its edges cross.
                    const std::array<glm::dvec3, 4> corners = faceCorners(shape, axis, side == 1);
                    std::vector<glm::dvec3> crossings;
                    for (std::size_t i = 0; i < 4; ++i) {
                        const glm::dvec3 p = transformed(m, corners[i]);
                        const glm::dvec3 q = transformed(m, corners[(i + 1) % 4]);
                        const double dp = p[slice.axis] - slice.positionMm;
                        const double dq = q[slice.axis] - slice.positionMm;
                        if ((dp < 0.0) == (dq < 0.0) || dp == dq) continue;
                        crossings.push_back(p + (dp / (dp - dq)) * (q - p));
                    }
                    if (crossings.size() < 2) continue;
                    cut = true;
                    marks.push_back({slice.windowOf(crossings[0]),
                                     slice.windowOf(crossings[1]),
                                     false,
                                     {ClipGrab::Kind::Faces, index, 1u << (2 * axis + side)}});
                }
            // The knob that moves the whole box: its centre, seen on the plane.
            if (cut) {
                const glm::dvec2 centre =
                    slice.windowOf(transformed(m, 0.5 * (shape.boxMin + shape.boxMax)));
                marks.push_back({centre, centre, false, {ClipGrab::Kind::Move, index, 0}});
            }
        } else if (shape.kind == Kind::Sphere) {
            const glm::dvec3 centre = transformed(m, shape.centre);
            const double radius = shape.radiusMm * uniformScale(m);
            const double offset = centre[slice.axis] - slice.positionMm;
            if (std::abs(offset) >= radius) continue;
            glm::dvec3 onPlane = centre;
            onPlane[slice.axis] = slice.positionMm;
            glm::dvec3 along(0.0);
            along[(slice.axis + 1) % 3] = std::sqrt(radius * radius - offset * offset);
            const glm::dvec2 middle = slice.windowOf(onPlane);
            const double pixels = glm::length(slice.windowOf(onPlane + along) - middle);
            marks.push_back(
                {middle, glm::dvec2(pixels, 0.0), true, {ClipGrab::Kind::Radius, index, 0}});
            marks.push_back({middle, middle, false, {ClipGrab::Kind::Move, index, 0}});
        }
    }
    // A plane's line across the view: where the plane's signed distance, affine in the window
    // point, is zero.
    const glm::dvec2 middle = 0.5 * (windowMin + windowMax);
    const double reach = glm::length(windowMax - windowMin);
    for (std::size_t i = 0; i < geometry.planes.size(); ++i) {
        const render::ClipPlane& plane = geometry.planes[i];
        const auto distance = [&](glm::dvec2 w) {
            return glm::dot(slice.worldOf(w) - plane.pointWorld, plane.normalWorld);
        };
        const double f0 = distance(middle);
        const glm::dvec2 gradient(distance(middle + glm::dvec2(1, 0)) - f0,
                                  distance(middle + glm::dvec2(0, 1)) - f0);
        const double g = glm::length(gradient);
        if (g < 1e-9 * glm::length(plane.normalWorld)) continue; // parallel to the slice
        const glm::dvec2 foot = middle - f0 * gradient / (g * g);
        const glm::dvec2 direction = glm::dvec2(-gradient.y, gradient.x) / g;
        marks.push_back({foot - reach * direction,
                         foot + reach * direction,
                         false,
                         {ClipGrab::Kind::Plane, i, 0}});
    }
    return marks;
}

std::optional<ClipGrab> grabOnSlice(const ClipGeometry& geometry, const SliceProjection& slice,
                                    glm::dvec2 at, double reachPixels)
{
    const glm::dvec2 far(1e5);
    const std::vector<SliceMark> marks = sliceMarks(geometry, slice, at - far, at + far);
    std::vector<std::pair<double, const SliceMark*>> near;
    for (const SliceMark& mark : marks) {
        const double d = mark.circle ? std::abs(glm::length(at - mark.a) - mark.b.x)
                                     : distanceToSegment(at, mark.a, mark.b);
        if (d <= reachPixels) near.emplace_back(d, &mark);
    }
    std::sort(near.begin(), near.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    if (!near.empty()) {
        ClipGrab grab = near[0].second->grab;
        // Two edges of one box near their corner: both faces, if they are of different axes.
        if (grab.kind == ClipGrab::Kind::Faces)
            for (std::size_t i = 1; i < near.size(); ++i) {
                const ClipGrab& other = near[i].second->grab;
                const auto axisOf = [](unsigned faces) {
                    return faces & 0b000011u ? 0 : faces & 0b001100u ? 1 : 2;
                };
                if (other.kind == ClipGrab::Kind::Faces && other.index == grab.index &&
                    axisOf(other.faces) != axisOf(grab.faces)) {
                    grab.faces |= other.faces;
                    break;
                }
            }
        return grab;
    }
    return std::nullopt;
}

std::vector<Handle3D> handles3D(const ClipGeometry& geometry, const glm::dvec3& viewRight)
{
    std::vector<Handle3D> handles;
    const glm::dmat4& m = geometry.worldFromObject;
    const glm::dmat3 linear(m);
    for (const auto& [index, shape] : geometry.shapes) {
        if (shape.kind == Kind::Box) {
            const glm::dvec3 centre = 0.5 * (shape.boxMin + shape.boxMax);
            for (int axis = 0; axis < 3; ++axis)
                for (int side = 0; side < 2; ++side) {
                    glm::dvec3 face = centre;
                    face[axis] = side ? shape.boxMax[axis] : shape.boxMin[axis];
                    glm::dvec3 normal(0.0);
                    normal[axis] = side ? 1.0 : -1.0;
                    handles.push_back({transformed(m, face),
                                       glm::normalize(linear * normal),
                                       {ClipGrab::Kind::Faces, index, 1u << (2 * axis + side)}});
                }
            handles.push_back(
                {transformed(m, centre), glm::dvec3(0.0), {ClipGrab::Kind::Move, index, 0}});
        } else if (shape.kind == Kind::Sphere) {
            const glm::dvec3 centre = transformed(m, shape.centre);
            const double radius = shape.radiusMm * uniformScale(m);
            handles.push_back({centre, glm::dvec3(0.0), {ClipGrab::Kind::Move, index, 0}});
            const glm::dvec3 right = glm::normalize(viewRight);
            handles.push_back({centre + radius * right, right, {ClipGrab::Kind::Radius, index, 0}});
        }
    }
    for (std::size_t i = 0; i < geometry.planes.size(); ++i)
        handles.push_back({geometry.planes[i].pointWorld,
                           glm::normalize(geometry.planes[i].normalWorld),
                           {ClipGrab::Kind::Plane, i, 0}});
    return handles;
}

segmentation::Shape draggedShape(const segmentation::Shape& start, const ClipGrab& grab,
                                 const glm::dmat4& worldFromObject, const glm::dvec3& from,
                                 const glm::dvec3& to, double minimumMm)
{
    const glm::dmat4 objectFromWorld = glm::inverse(worldFromObject);
    const glm::dvec3 p = transformed(objectFromWorld, from);
    const glm::dvec3 q = transformed(objectFromWorld, to);
    const glm::dvec3 delta = q - p;
    segmentation::Shape shape = start;
    switch (grab.kind) {
    case ClipGrab::Kind::Faces:
        for (int axis = 0; axis < 3; ++axis) {
            if (grab.faces & (1u << (2 * axis)))
                shape.boxMin[axis] =
                    std::min(start.boxMin[axis] + delta[axis], start.boxMax[axis] - minimumMm);
            if (grab.faces & (1u << (2 * axis + 1)))
                shape.boxMax[axis] =
                    std::max(start.boxMax[axis] + delta[axis], start.boxMin[axis] + minimumMm);
        }
        break;
    case ClipGrab::Kind::Move:
        if (start.kind == Kind::Box) {
            shape.boxMin += delta;
            shape.boxMax += delta;
        } else {
            shape.centre += delta;
        }
        break;
    case ClipGrab::Kind::Radius:
        shape.radiusMm =
            std::max(start.radiusMm + glm::length(q - start.centre) - glm::length(p - start.centre),
                     minimumMm);
        break;
    case ClipGrab::Kind::Plane: break;
    }
    return shape;
}

render::ClipPlane draggedPlane(const render::ClipPlane& start, const glm::dvec3& from,
                               const glm::dvec3& to)
{
    const glm::dvec3 normal = glm::normalize(start.normalWorld);
    render::ClipPlane plane = start;
    plane.pointWorld += glm::dot(to - from, normal) * normal;
    return plane;
}

} // namespace volclip::app
