#include "volclip/render/Tags.h"

#include <gtest/gtest.h>

#include <random>

namespace volclip::render {
namespace {

/// A ball of tag 1 in a 24^3 tag volume, tagged at the voxel centres.
io::LabelMap ballTags(const glm::vec3& centre, float radius)
{
    io::LabelMap map;
    map.grid.dims = {24, 24, 24};
    map.labels.assign(24 * 24 * 24, 0);
    for (int z = 0; z < 24; ++z)
        for (int y = 0; y < 24; ++y)
            for (int x = 0; x < 24; ++x)
                if (glm::length(glm::vec3(x, y, z) - centre) < radius)
                    map.labels[map.grid.index(x, y, z)] = 1;
    return map;
}

TEST(TagsTest, SmoothBoundariesFollowTheSurfaceBetterThanNearest)
{
    // Nearest sampling makes a tag's boundary the voxels' cube faces (VTK's label masks look
    // blocky); the trilinear vote follows the surface between the voxel centres.
    const glm::vec3 centre(11.3f, 12.1f, 11.7f);
    const float radius = 6.4f;
    const io::LabelMap map = ballTags(centre, radius);
    std::mt19937 random(7);
    std::uniform_real_distribution<float> offset(-1.5f, 1.5f);
    std::uniform_real_distribution<float> angle(0.0f, 6.2831853f);
    std::uniform_real_distribution<float> height(-1.0f, 1.0f);
    int wrongNearest = 0;
    int wrongSmooth = 0;
    const int samples = 20000;
    for (int s = 0; s < samples; ++s) {
        // Points within 1.5 voxels of the sphere: where the two can differ.
        const float z = height(random);
        const float a = angle(random);
        const glm::vec3 direction(std::sqrt(1 - z * z) * std::cos(a),
                                  std::sqrt(1 - z * z) * std::sin(a), z);
        const glm::vec3 p = centre + direction * (radius + offset(random));
        const std::uint16_t truth = glm::length(p - centre) < radius ? 1 : 0;
        wrongNearest += tagAt(map, p, false) != truth;
        wrongSmooth += tagAt(map, p, true) != truth;
    }
    std::cout << "[ tags     ] misclassified near a sphere: nearest "
              << 100.0 * wrongNearest / samples << " %, smooth " << 100.0 * wrongSmooth / samples
              << " %\n";
    EXPECT_LT(wrongSmooth, wrongNearest * 3 / 4);
}

TEST(TagsTest, VotePicksTheHeaviestTagAndNearestTheClosestVoxel)
{
    io::LabelMap map;
    map.grid.dims = {2, 2, 2};
    // Corner x=0 (four voxels) tag 3, x=1 tags 5, 5, 5, 7.
    map.labels = {3, 5, 3, 5, 3, 5, 3, 7};
    EXPECT_EQ(tagAt(map, {0.3f, 0.5f, 0.5f}, true), 3); // weight 0.7 for tag 3
    EXPECT_EQ(tagAt(map, {0.6f, 0.5f, 0.5f}, true), 5); // 0.45 for 5 beats 0.4 for 3
    EXPECT_EQ(tagAt(map, {0.95f, 0.95f, 0.95f}, true), 7);
    EXPECT_EQ(tagAt(map, {0.6f, 0.9f, 0.9f}, false), 7);  // nearest: voxel (1, 1, 1)
    EXPECT_EQ(tagAt(map, {-3.0f, 0.0f, 0.0f}, false), 3); // clamped to the volume
}

TEST(TagsTest, TablesTintHideAndScale)
{
    TransferFunction base;
    base.points = {{0.0, glm::dvec3(1.0, 1.0, 1.0), 0.0}, {100.0, glm::dvec3(1.0, 1.0, 1.0), 0.8}};
    TagSet tags;
    tags.styles.resize(3);
    tags.styles[0].colour = {1.0f, 0.0f, 0.0f};
    tags.styles[1].visible = false;
    tags.styles[2].opacity = 0.5f;
    TransferFunction own = base;
    own.points = {{-100.0, glm::dvec3(0.0, 0.0, 1.0), 0.2}, {0.0, glm::dvec3(0.0, 0.0, 1.0), 0.2}};
    tags.styles[2].tf = own;
    const TagTables tables = bakeTagTables(base, tags, 201);
    ASSERT_EQ(tables.rows.size(), 4u);
    for (const TransferTable& row : tables.rows) {
        EXPECT_DOUBLE_EQ(row.domainMin, -100.0); // the union of the domains
        EXPECT_DOUBLE_EQ(row.domainMax, 100.0);
    }
    const glm::vec4 untagged = tables.rows[0].lookup(100.0);
    EXPECT_NEAR(untagged.a, 0.8f, 1e-6f);
    EXPECT_NEAR(tables.rows[0].lookup(-50.0).a, 0.0f, 1e-6f); // base clamps below its domain
    EXPECT_EQ(glm::vec3(tables.rows[1].lookup(100.0)), glm::vec3(1.0f, 0.0f, 0.0f));
    EXPECT_NEAR(tables.rows[1].lookup(100.0).a, 0.8f, 1e-6f);
    EXPECT_EQ(tables.rows[2].lookup(100.0).a, 0.0f);
    EXPECT_NEAR(tables.rows[3].lookup(-50.0).a, 0.1f, 1e-6f);
    EXPECT_NEAR(tables.rows[3].lookup(-50.0).b, 1.0f, 1e-6f);
}

TEST(TagsTest, PerTagTransferFunctionsClassifyAsTheTagTables)
{
    TransferFunction base;
    base.points = {{0.0, glm::dvec3(0.2, 0.4, 0.9), 0.0},
                   {60.0, glm::dvec3(0.9, 0.6, 0.3), 0.3},
                   {100.0, glm::dvec3(1.0, 1.0, 1.0), 0.8}};
    TagSet tags;
    tags.styles.resize(3);
    tags.styles[0].colour = {0.2f, 0.9f, 0.4f};
    tags.styles[0].opacity = 0.5f;
    tags.styles[1].visible = false;
    TransferFunction own = base;
    own.points = {{10.0, glm::dvec3(0.0, 0.0, 1.0), 0.2}, {90.0, glm::dvec3(1.0, 0.0, 0.0), 0.6}};
    tags.styles[2].tf = own;
    const TagTables tables = bakeTagTables(base, tags, 1024);
    for (std::size_t tag = 1; tag <= 3; ++tag) {
        const TransferFunction tf = tagTransferFunction(base, tags.styles[tag - 1]);
        for (double value = 0.0; value <= 100.0; value += 2.5) {
            const glm::dvec4 expected(tables.rows[tag].lookup(value));
            const glm::dvec4 actual = tf.evaluate(value);
            // The tables are 1024 entries over the domain: linear interpolation of a sampled
            // function, within a table step's change of the steepest segment.
            EXPECT_NEAR(actual.r, expected.r, 2e-3) << tag << " at " << value;
            EXPECT_NEAR(actual.g, expected.g, 2e-3) << tag << " at " << value;
            EXPECT_NEAR(actual.b, expected.b, 2e-3) << tag << " at " << value;
            EXPECT_NEAR(actual.a, expected.a, 2e-3) << tag << " at " << value;
        }
    }
}

} // namespace
} // namespace volclip::render
