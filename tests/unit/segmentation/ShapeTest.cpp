#include "volclip/segmentation/Shape.h"

#include "volclip/core/Error.h"

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <tuple>

namespace volclip::segmentation {
namespace {

TEST(ShapeParse, GoodStrings)
{
    const Shape sphere = Shape::parse("sphere:1,-2.5,3e1,4");
    EXPECT_EQ(sphere.kind, Shape::Kind::Sphere);
    EXPECT_EQ(sphere.centre, glm::dvec3(1.0, -2.5, 30.0));
    EXPECT_EQ(sphere.radiusMm, 4.0);

    const Shape box = Shape::parse("box:-1,-2,-3,1,+2,3.5");
    EXPECT_EQ(box.kind, Shape::Kind::Box);
    EXPECT_EQ(box.boxMin, glm::dvec3(-1.0, -2.0, -3.0));
    EXPECT_EQ(box.boxMax, glm::dvec3(1.0, 2.0, 3.5));

    const Shape cylinder = Shape::parse("cylinder:0,5,-5,12.5,y");
    EXPECT_EQ(cylinder.kind, Shape::Kind::Cylinder);
    EXPECT_EQ(cylinder.centre, glm::dvec3(0.0, 5.0, -5.0));
    EXPECT_EQ(cylinder.radiusMm, 12.5);
    EXPECT_EQ(cylinder.axis, 1);
    EXPECT_EQ(Shape::parse("cylinder:0,0,0,1,x").axis, 0);
    EXPECT_EQ(Shape::parse("cylinder:0,0,0,1,z").axis, 2);
}

TEST(ShapeParse, BadStringsNameTheFlagAndTheText)
{
    const char* bad[] = {
        "sphere:1,2",
        "sphere:1,2,3,0",
        "sphere:1,2,3,-1",
        "sphere:a,2,3,4",
        "sphere:1,2,3,4,5",
        "sphere:1,,3,4",
        "sphere:1,2,3,4x",
        "sphere:1,2,3,nan",
        "sphere:1,2,3,inf",
        "sphere",
        "sphere:",
        "",
        "box:0,0,0,1,1",
        "box:0,0,0,1,0,1",
        "box:2,0,0,1,1,1",
        "cylinder:0,0,0,1",
        "cylinder:0,0,0,1,w",
        "cylinder:0,0,0,0,z",
        "cylinder:0,0,0,1,z,1",
        "cone:0,0,0,1",
        "Sphere:0,0,0,1",
        " sphere:0,0,0,1",
    };
    for (const char* text : bad) {
        try {
            (void)Shape::parse(text, "--clip-shape");
            ADD_FAILURE() << "accepted '" << text << "'";
        } catch (const Error& error) {
            const std::string message = error.what();
            EXPECT_NE(message.find("--clip-shape"), std::string::npos) << message;
            EXPECT_NE(message.find(text), std::string::npos) << message;
        }
    }
    try {
        (void)Shape::parse("sphere:1,2", "--clip-probe");
        ADD_FAILURE() << "accepted";
    } catch (const Error& error) {
        EXPECT_EQ(std::string(error.what()), "--clip-probe sphere:1,2: expected sphere:CX,CY,CZ,R");
    }
    EXPECT_THROW((void)Shape::parse("sphere:0,0,0,-2"), Error);
}

TEST(ShapeDistance, SphereBoxCylinderAtKnownPoints)
{
    Shape sphere;
    sphere.centre = {1.0, 2.0, 3.0};
    sphere.radiusMm = 5.0;
    EXPECT_DOUBLE_EQ(sphere.signedDistanceMm({1.0, 2.0, 3.0}), -5.0);
    EXPECT_DOUBLE_EQ(sphere.signedDistanceMm({1.0, 2.0, 8.0}), 0.0);
    EXPECT_DOUBLE_EQ(sphere.signedDistanceMm({4.0, 6.0, 3.0}), 0.0);
    EXPECT_DOUBLE_EQ(sphere.signedDistanceMm({1.0, 12.0, 3.0}), 5.0);

    Shape box;
    box.kind = Shape::Kind::Box;
    box.boxMin = {0.0, 0.0, 0.0};
    box.boxMax = {10.0, 20.0, 30.0};
    EXPECT_DOUBLE_EQ(box.signedDistanceMm({5.0, 10.0, 15.0}), -5.0); // nearest faces: x
    EXPECT_DOUBLE_EQ(box.signedDistanceMm({8.0, 10.0, 15.0}), -2.0);
    EXPECT_DOUBLE_EQ(box.signedDistanceMm({5.0, 19.0, 15.0}), -1.0);
    EXPECT_DOUBLE_EQ(box.signedDistanceMm({5.0, 10.0, 33.0}), 3.0);  // face
    EXPECT_DOUBLE_EQ(box.signedDistanceMm({-3.0, 24.0, 15.0}), 5.0); // edge: 3-4-5
    EXPECT_DOUBLE_EQ(box.signedDistanceMm({-1.0, -2.0, -2.0}), 3.0); // corner: 1-2-2
    EXPECT_DOUBLE_EQ(box.signedDistanceMm({10.0, 20.0, 30.0}), 0.0); // on the corner

    Shape cylinder;
    cylinder.kind = Shape::Kind::Cylinder;
    cylinder.centre = {0.0, 0.0, 0.0};
    cylinder.radiusMm = 4.0;
    cylinder.axis = 0;
    cylinder.halfLengthMm = 10.0;
    EXPECT_DOUBLE_EQ(cylinder.signedDistanceMm({0.0, 0.0, 0.0}), -4.0);
    EXPECT_DOUBLE_EQ(cylinder.signedDistanceMm({9.0, 1.0, 0.0}), -1.0);  // cap is nearer
    EXPECT_DOUBLE_EQ(cylinder.signedDistanceMm({3.0, 0.0, 7.0}), 3.0);   // side
    EXPECT_DOUBLE_EQ(cylinder.signedDistanceMm({-12.0, 0.0, 3.0}), 2.0); // beyond the cap
    EXPECT_DOUBLE_EQ(cylinder.signedDistanceMm({13.0, 8.0, 0.0}), 5.0);  // rim: 3-4-5
    Shape endless = cylinder;
    endless.halfLengthMm = Shape{}.halfLengthMm;
    EXPECT_DOUBLE_EQ(endless.signedDistanceMm({500.0, 0.0, 6.0}), 2.0);
}

struct MeshFacts {
    bool closedAndOriented = true; // every directed edge once, and its reverse once
    bool duplicateVertices = false;
    long eulerCharacteristic = 0;
    double volume = 0.0;
};

/// Closed, consistently oriented 2-manifold edges, and the enclosed volume by the divergence
/// theorem (sum of signed tetrahedra to the origin): positive when the normals point out.
MeshFacts meshFacts(const io::Mesh& mesh)
{
    MeshFacts facts;
    std::map<std::pair<unsigned, unsigned>, int> directed;
    for (const auto& t : mesh.triangles) {
        for (int e = 0; e < 3; ++e) ++directed[{t[e], t[(e + 1) % 3]}];
        const glm::dvec3 a(mesh.positions[t.x]), b(mesh.positions[t.y]), c(mesh.positions[t.z]);
        facts.volume += glm::dot(a, glm::cross(b, c)) / 6.0;
    }
    for (const auto& [edge, count] : directed) {
        const auto reverse = directed.find({edge.second, edge.first});
        if (count != 1 || reverse == directed.end() || reverse->second != 1) {
            facts.closedAndOriented = false;
        }
    }
    std::set<std::tuple<float, float, float>> distinct;
    for (const auto& p : mesh.positions) distinct.insert({p.x, p.y, p.z});
    facts.duplicateVertices = distinct.size() != mesh.positions.size();
    facts.eulerCharacteristic =
        long(mesh.positions.size()) - long(directed.size() / 2) + long(mesh.triangles.size());
    return facts;
}

TEST(ShapeMesh, SphereIsClosedOutwardWithTheRightVolume)
{
    Shape sphere;
    sphere.centre = {10.0, -20.0, 30.0};
    sphere.radiusMm = 15.0;
    const io::Mesh mesh = sphere.mesh(64);
    const MeshFacts facts = meshFacts(mesh);
    EXPECT_TRUE(facts.closedAndOriented);
    EXPECT_FALSE(facts.duplicateVertices);
    EXPECT_EQ(facts.eulerCharacteristic, 2);
    // Inscribed, so a little smaller than the sphere: about 2 (pi / n)^2 / 3 ~ 0.16% at n = 64.
    const double exact = 4.0 / 3.0 * std::numbers::pi * std::pow(sphere.radiusMm, 3.0);
    EXPECT_GT(facts.volume, 0.99 * exact);
    EXPECT_LT(facts.volume, exact);
    for (const auto& p : mesh.positions) {
        EXPECT_NEAR(sphere.signedDistanceMm(glm::dvec3(p)), 0.0, 1e-5);
    }
    EXPECT_TRUE(meshFacts(sphere.mesh(3)).closedAndOriented);
}

TEST(ShapeMesh, BoxIsTwelveOutwardTriangles)
{
    Shape box;
    box.kind = Shape::Kind::Box;
    box.boxMin = {-1.0, 2.0, 3.0};
    box.boxMax = {4.0, 5.0, 10.0};
    const io::Mesh mesh = box.mesh();
    EXPECT_EQ(mesh.positions.size(), 8u);
    EXPECT_EQ(mesh.triangles.size(), 12u);
    const MeshFacts facts = meshFacts(mesh);
    EXPECT_TRUE(facts.closedAndOriented);
    EXPECT_FALSE(facts.duplicateVertices);
    EXPECT_EQ(facts.eulerCharacteristic, 2);
    EXPECT_NEAR(facts.volume, 5.0 * 3.0 * 7.0, 1e-4);
    // Each triangle's normal points away from the centre.
    const glm::dvec3 middle = 0.5 * (box.boxMin + box.boxMax);
    for (const auto& t : mesh.triangles) {
        const glm::dvec3 a(mesh.positions[t.x]), b(mesh.positions[t.y]), c(mesh.positions[t.z]);
        EXPECT_GT(glm::dot(glm::cross(b - a, c - a), (a + b + c) / 3.0 - middle), 0.0);
    }
}

TEST(ShapeMesh, CappedCylinderOnEachAxis)
{
    for (int axis = 0; axis < 3; ++axis) {
        Shape cylinder;
        cylinder.kind = Shape::Kind::Cylinder;
        cylinder.centre = {1.0, 2.0, 3.0};
        cylinder.radiusMm = 6.0;
        cylinder.axis = axis;
        cylinder.halfLengthMm = 8.0;
        const int n = 48;
        const io::Mesh mesh = cylinder.mesh(n);
        const MeshFacts facts = meshFacts(mesh);
        EXPECT_TRUE(facts.closedAndOriented) << "axis " << axis;
        EXPECT_FALSE(facts.duplicateVertices) << "axis " << axis;
        EXPECT_EQ(facts.eulerCharacteristic, 2) << "axis " << axis;
        // An inscribed n-gon prism: n / 2 sin(2 pi / n) r^2 times the length.
        const double prism = 0.5 * n * std::sin(2.0 * std::numbers::pi / n) * 36.0 * 16.0;
        EXPECT_NEAR(facts.volume, prism, 1e-4 * prism) << "axis " << axis;
        for (const auto& p : mesh.positions) {
            EXPECT_LE(cylinder.signedDistanceMm(glm::dvec3(p)), 1e-5);
        }
    }
}

TEST(ShapeField, DistanceFromShapeIsTheClampedSdfAtVoxelCentres)
{
    Shape box;
    box.kind = Shape::Kind::Box;
    box.boxMin = {-5.0, -4.0, -3.0};
    box.boxMax = {6.0, 3.0, 2.0};
    io::Grid grid;
    grid.dims = {20, 18, 16};
    grid.worldFromVoxel =
        glm::rotate(glm::dmat4(1.0), 0.4, glm::normalize(glm::dvec3(1.0, 1.0, 0.0)));
    grid.worldFromVoxel = glm::scale(grid.worldFromVoxel, glm::dvec3(0.7, 0.9, 1.1));
    grid.worldFromVoxel[3] = glm::dvec4(-7.0, -8.0, -8.0, 1.0);
    const DistanceField field = distanceFromShape(box, grid, 2.0f);
    ASSERT_EQ(field.distanceMm.size(), grid.voxelCount());
    EXPECT_EQ(field.bandMm, 2.0f);
    int inside = 0, clamped = 0;
    for (int k = 0; k < grid.dims.z; ++k) {
        for (int j = 0; j < grid.dims.y; ++j) {
            for (int i = 0; i < grid.dims.x; ++i) {
                const glm::dvec3 p(grid.worldFromVoxel * glm::dvec4(i, j, k, 1.0));
                const double expected = std::clamp(box.signedDistanceMm(p), -2.0, 2.0);
                const float d = field.distanceMm[grid.index(i, j, k)];
                ASSERT_NEAR(d, expected, 1e-6) << i << "," << j << "," << k;
                inside += d < 0.0f;
                clamped += std::abs(d) == 2.0f;
            }
        }
    }
    EXPECT_GT(inside, 100);
    EXPECT_GT(clamped, 100);
}

} // namespace
} // namespace volclip::segmentation
