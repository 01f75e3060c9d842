// The clip handles' geometry (no window, no GL): what a slice shows of a box, a sphere and a
// plane, what a press grabs there, and what a drag makes of the shape under a turned and scaled
// clip transform.

#include "ClipHandles.h"

#include "volclip/render/ClipObject.h"

#include <gtest/gtest.h>

using namespace volclip::app;
using volclip::render::ClipPlane;
using volclip::segmentation::Shape;

namespace {

/// An axial slice (z = positionMm) seen at 2 window pixels per mm, x to the right and y down.
SliceProjection axialAt(double positionMm)
{
    SliceProjection slice;
    slice.axis = 2;
    slice.positionMm = positionMm;
    slice.windowOf = [](const glm::dvec3& w) { return glm::dvec2(2.0 * w.x, -2.0 * w.y); };
    slice.worldOf = [positionMm](const glm::dvec2& p) {
        return glm::dvec3(0.5 * p.x, -0.5 * p.y, positionMm);
    };
    return slice;
}

ClipGeometry boxGeometry()
{
    ClipGeometry geometry;
    geometry.shapes.emplace_back(0, Shape::parse("box:-10,-20,-30,10,20,30"));
    return geometry;
}

} // namespace

TEST(ClipHandlesTest, ABoxCutByTheSliceShowsItsFourSideFacesAndACentreKnob)
{
    const std::vector<SliceMark> marks =
        sliceMarks(boxGeometry(), axialAt(5.0), glm::dvec2(-100), glm::dvec2(100));
    unsigned faces = 0;
    int knobs = 0;
    for (const SliceMark& mark : marks) {
        if (mark.grab.kind == ClipGrab::Kind::Move) {
            ++knobs;
            EXPECT_EQ(mark.a, glm::dvec2(0.0));
            continue;
        }
        ASSERT_EQ(mark.grab.kind, ClipGrab::Kind::Faces);
        faces |= mark.grab.faces;
        // The x+ face's edge: x = 10 mm, from y = -20 to 20: window x 20, y from -40 to 40.
        if (mark.grab.faces == 0b10u) {
            EXPECT_DOUBLE_EQ(mark.a.x, 20.0);
            EXPECT_DOUBLE_EQ(mark.b.x, 20.0);
            EXPECT_DOUBLE_EQ(std::abs(mark.a.y - mark.b.y), 80.0);
        }
    }
    EXPECT_EQ(faces, 0b001111u) << "x and y faces; the z faces lie off the plane";
    EXPECT_EQ(knobs, 1);
    // A slice past the box shows nothing of it.
    EXPECT_TRUE(
        sliceMarks(boxGeometry(), axialAt(31.0), glm::dvec2(-100), glm::dvec2(100)).empty());
}

TEST(ClipHandlesTest, APressGrabsTheNearestEdgeBothFacesAtACornerAndNothingElsewhere)
{
    const ClipGeometry geometry = boxGeometry();
    const SliceProjection slice = axialAt(0.0);
    const auto grab = [&](glm::dvec2 at) { return grabOnSlice(geometry, slice, at, 6.0); };
    ASSERT_TRUE(grab({23.0, 10.0}));
    EXPECT_EQ(grab({23.0, 10.0})->faces, 0b10u) << "x+ edge, 3 px away";
    EXPECT_FALSE(grab({27.0, 10.0})) << "7 px off the edge";
    const std::optional<ClipGrab> corner = grab({21.0, -41.0}); // x = 10, y = 20: x+ and y+
    ASSERT_TRUE(corner);
    EXPECT_EQ(corner->faces, 0b1010u);
    ASSERT_TRUE(grab({1.0, 1.0}));
    EXPECT_EQ(grab({1.0, 1.0})->kind, ClipGrab::Kind::Move);
    EXPECT_FALSE(grab({10.0, 20.0})) << "inside, away from the knob: the crosshair's";
}

TEST(ClipHandlesTest, ADragMovesTheGrabbedFacesByTheDragInTheShapesOwnCoordinates)
{
    const Shape box = Shape::parse("box:-10,-20,-30,10,20,30");
    // Turned 90 degrees about z and scaled 2 about the origin: object +x is world +y.
    const glm::dmat4 worldFromObject = volclip::render::transformAboutCentre(
        glm::dvec3(0.0), glm::dvec3(5.0, 0.0, 0.0), glm::dvec3(0.0, 0.0, 90.0), 2.0);
    // 6 mm along world +y is 3 mm along object +x.
    const Shape pulled = draggedShape(box, {ClipGrab::Kind::Faces, 0, 0b10u}, worldFromObject,
                                      glm::dvec3(0.0, 1.0, 0.0), glm::dvec3(0.0, 7.0, 0.0));
    EXPECT_NEAR(pulled.boxMax.x, 13.0, 1e-9);
    EXPECT_EQ(pulled.boxMin, box.boxMin);
    EXPECT_EQ(pulled.boxMax.y, box.boxMax.y);
    // A face never passes the opposite one: at least 1 mm remains.
    const Shape crushed = draggedShape(box, {ClipGrab::Kind::Faces, 0, 0b10u}, glm::dmat4(1.0),
                                       glm::dvec3(0.0), glm::dvec3(-50.0, 0.0, 0.0));
    EXPECT_DOUBLE_EQ(crushed.boxMax.x, -9.0);
    // The whole box moves with a Move grab.
    const Shape moved = draggedShape(box, {ClipGrab::Kind::Move, 0, 0}, glm::dmat4(1.0),
                                     glm::dvec3(0.0), glm::dvec3(1.0, 2.0, 3.0));
    EXPECT_EQ(moved.boxMin, box.boxMin + glm::dvec3(1.0, 2.0, 3.0));
    EXPECT_EQ(moved.boxMax, box.boxMax + glm::dvec3(1.0, 2.0, 3.0));
}

TEST(ClipHandlesTest, ASpheresOutlineSetsItsRadiusAndAPlaneMovesAlongItsNormal)
{
    ClipGeometry geometry;
    geometry.shapes.emplace_back(2, Shape::parse("sphere:0,0,6,10"));
    geometry.planes.push_back({glm::dvec3(0.0, 0.0, 0.0), glm::dvec3(1.0, 1.0, 0.0)});
    const std::vector<SliceMark> marks =
        sliceMarks(geometry, axialAt(0.0), glm::dvec2(-100), glm::dvec2(100));
    ASSERT_EQ(marks.size(), 3u); // the outline, its knob, the plane's line
    EXPECT_TRUE(marks[0].circle);
    EXPECT_NEAR(marks[0].b.x, 2.0 * 8.0, 1e-9) << "radius 8 mm where z = 0 cuts it, 2 px per mm";
    const std::optional<ClipGrab> radius =
        grabOnSlice(geometry, axialAt(0.0), glm::dvec2(0.0, 17.0), 6.0);
    ASSERT_TRUE(radius);
    EXPECT_EQ(radius->kind, ClipGrab::Kind::Radius);
    EXPECT_EQ(radius->index, 2u);
    const Shape grown = draggedShape(geometry.shapes[0].second, *radius, glm::dmat4(1.0),
                                     glm::dvec3(8.0, 0.0, 0.0), glm::dvec3(12.0, 0.0, 0.0));
    EXPECT_NEAR(grown.radiusMm, 10.0 + (std::hypot(12.0, 6.0) - std::hypot(8.0, 6.0)), 1e-9);
    // The plane x + y = 0 crosses the slice as a line through the origin.
    EXPECT_EQ(marks[2].grab.kind, ClipGrab::Kind::Plane);
    EXPECT_NEAR(glm::dot(marks[2].a, glm::dvec2(1.0, -1.0)), 0.0, 1e-6);
    const ClipPlane moved =
        draggedPlane(geometry.planes[0], glm::dvec3(0.0), glm::dvec3(4.0, 0.0, 0.0));
    EXPECT_NEAR(moved.pointWorld.x, 2.0, 1e-9);
    EXPECT_NEAR(moved.pointWorld.y, 2.0, 1e-9);
}

TEST(ClipHandlesTest, TheThreeDViewHasSixFaceHandlesAndACentrePerBoxPointingOutward)
{
    const std::vector<Handle3D> handles = handles3D(boxGeometry(), glm::dvec3(1.0, 0.0, 0.0));
    ASSERT_EQ(handles.size(), 7u);
    for (const Handle3D& handle : handles) {
        if (handle.grab.kind == ClipGrab::Kind::Move) {
            EXPECT_EQ(handle.world, glm::dvec3(0.0));
            continue;
        }
        // Each face's centre, with its outward normal.
        EXPECT_GT(glm::dot(handle.world, handle.direction), 0.0);
        EXPECT_NEAR(glm::length(handle.direction), 1.0, 1e-12);
    }
}

TEST(ClipHandlesTest, UnderATurnedAndScaledClipTheMarksAndGrabsFollowTheTurnedShape)
{
    // Turned 90 degrees about z and scaled 1.5 about the origin: the box's object +x face
    // (x = 10) lies at world y = 15, its y faces at world x = -30 and 30.
    ClipGeometry geometry = boxGeometry();
    geometry.worldFromObject = volclip::render::transformAboutCentre(
        glm::dvec3(0.0), glm::dvec3(0.0), glm::dvec3(0.0, 0.0, 90.0), 1.5);
    const SliceProjection slice = axialAt(0.0);
    bool found = false;
    for (const SliceMark& mark : sliceMarks(geometry, slice, glm::dvec2(-200), glm::dvec2(200)))
        if (mark.grab.kind == ClipGrab::Kind::Faces && mark.grab.faces == 0b10u) {
            found = true;
            EXPECT_NEAR(mark.a.y, -30.0, 1e-9) << "world y 15 at 2 px per mm, y down";
            EXPECT_NEAR(mark.b.y, -30.0, 1e-9);
            EXPECT_NEAR(std::abs(mark.a.x - mark.b.x), 2.0 * 60.0, 1e-9);
        }
    EXPECT_TRUE(found);
    const std::optional<ClipGrab> grab = grabOnSlice(geometry, slice, glm::dvec2(10.0, -33.0));
    ASSERT_TRUE(grab);
    EXPECT_EQ(grab->faces, 0b10u);
    // Dragged 3 mm along world y: 2 mm along the object's x.
    const Shape pulled = draggedShape(geometry.shapes[0].second, *grab, geometry.worldFromObject,
                                      slice.worldOf({10.0, -33.0}), slice.worldOf({10.0, -39.0}));
    EXPECT_NEAR(pulled.boxMax.x, 12.0, 1e-9);
}

TEST(ClipHandlesTest, ASphereIn3DHasItsCentreToMoveAndAPointOfItsOutlineForTheRadius)
{
    ClipGeometry geometry;
    geometry.shapes.emplace_back(1, Shape::parse("sphere:5,0,0,10"));
    geometry.worldFromObject = volclip::render::transformAboutCentre(
        glm::dvec3(0.0), glm::dvec3(0.0, 0.0, 2.0), glm::dvec3(0.0), 2.0);
    const glm::dvec3 right = glm::normalize(glm::dvec3(1.0, -1.0, 0.0));
    const std::vector<Handle3D> handles = handles3D(geometry, right);
    ASSERT_EQ(handles.size(), 2u);
    EXPECT_EQ(handles[0].grab.kind, ClipGrab::Kind::Move);
    EXPECT_NEAR(glm::length(handles[0].world - glm::dvec3(10.0, 0.0, 2.0)), 0.0, 1e-9);
    EXPECT_EQ(handles[1].grab.kind, ClipGrab::Kind::Radius);
    EXPECT_NEAR(glm::length(handles[1].world - handles[0].world), 20.0, 1e-9) << "radius x scale";
    EXPECT_NEAR(glm::length(handles[1].direction - right), 0.0, 1e-12);
}
