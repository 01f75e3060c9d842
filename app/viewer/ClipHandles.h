#pragma once

#include "volclip/render/ClipObject.h"
#include "volclip/segmentation/Shape.h"

#include <glm/glm.hpp>

#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

namespace volclip::app {

/// The handles of clip boxes, spheres and planes on the viewer's slices and 3D view (CPU only:
/// no GL, no ImGui). A handle drag changes the shape in its own (object) coordinates, so it
/// works under any clip transform; world points are RAS mm.

/// What a press grabbed.
struct ClipGrab {
    enum class Kind {
        Faces,  ///< box faces: each follows the drag along its axis
        Move,   ///< the whole box or sphere
        Radius, ///< a sphere's radius
        Plane,  ///< a clip plane, along its normal
    };
    Kind kind = Kind::Move;
    /// Plane: clip plane `index`; otherwise clip object `index`.
    std::size_t index = 0;
    /// Faces: bit 2 * axis for the face at boxMin[axis], 2 * axis + 1 for boxMax[axis].
    unsigned faces = 0;
    bool operator==(const ClipGrab&) const = default;
};

/// The clip geometry handles are drawn for: the shape objects (boxes and spheres, by object
/// index), the transform that places them, and the planes.
struct ClipGeometry {
    glm::dmat4 worldFromObject{1.0};
    std::vector<std::pair<std::size_t, segmentation::Shape>> shapes;
    std::vector<render::ClipPlane> planes;
};

/// A slice view: its plane (world axis `axis` = `positionMm`) and how world points map to window
/// pixels and back.
struct SliceProjection {
    int axis = 2;
    double positionMm = 0.0;
    std::function<glm::dvec2(const glm::dvec3&)> windowOf;
    std::function<glm::dvec3(const glm::dvec2&)> worldOf;
};

/// A part of a handle on a slice, in window pixels: a segment (a box face's edge, a plane's
/// line), a circle (a sphere's outline: centre a, radius b.x), or a point (a == b: the knob at a
/// box's or sphere's centre that moves the whole).
struct SliceMark {
    glm::dvec2 a{0.0}, b{0.0};
    bool circle = false;
    ClipGrab grab;
};

/// Every handle the slice shows: a segment per box face cut by the plane and a knob at the box's
/// centre, a circle and a knob per sphere cut by it, a segment per clip plane not parallel to it
/// (long enough to cross `windowMin`..`windowMax`).
std::vector<SliceMark> sliceMarks(const ClipGeometry& geometry, const SliceProjection& slice,
                                  glm::dvec2 windowMin, glm::dvec2 windowMax);

/// What a press at window point `at` grabs on the slice: the nearest mark within `reachPixels`
/// (a face's edge: that face, or both faces of two edges near their corner; a sphere's outline:
/// its radius; a plane's line: the plane; a centre knob: the whole box or sphere); nothing
/// elsewhere, so that clicks inside a clip box still place the crosshair.
std::optional<ClipGrab> grabOnSlice(const ClipGeometry& geometry, const SliceProjection& slice,
                                    glm::dvec2 at, double reachPixels = 6.0);

/// A handle in the 3D view: a point, and the unit world direction a drag moves it along (zero:
/// in the view plane, for Move).
struct Handle3D {
    glm::dvec3 world{0.0};
    glm::dvec3 direction{0.0};
    ClipGrab grab;
};

/// The 3D view's handles: a box's six face centres and its centre; a sphere's centre and a
/// point of its outline to the right of the view (`viewRight`); a plane's point.
std::vector<Handle3D> handles3D(const ClipGeometry& geometry, const glm::dvec3& viewRight);

/// `start` after a drag of `grab` from world point `from` to `to`: the faces, the whole shape or
/// the radius follow the drag, measured in the shape's own coordinates (a box keeps at least
/// `minimumMm` per side, a sphere that radius).
segmentation::Shape draggedShape(const segmentation::Shape& start, const ClipGrab& grab,
                                 const glm::dmat4& worldFromObject, const glm::dvec3& from,
                                 const glm::dvec3& to, double minimumMm = 1.0);

/// `start` moved along its normal by the drag's component along it.
render::ClipPlane draggedPlane(const render::ClipPlane& start, const glm::dvec3& from,
                               const glm::dvec3& to);

} // namespace volclip::app
