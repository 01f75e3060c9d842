// Several label maps on one volume (SceneSpec::moreLabels): merged on the first map's grid, each
// through its own transform, later labels over earlier ones, colliding ids renumbered with their
// names kept; the single map as before.

#include "SceneTestData.h"

#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"
#include "volclip/scene/Scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <string>

using namespace volclip;
namespace fs = std::filesystem;

namespace {

/// A box of voxels lo..hi (inclusive) of `labels` set to `id`.
void fillBox(io::LabelMap& labels, glm::ivec3 lo, glm::ivec3 hi, std::uint16_t id)
{
    for (int k = lo.z; k <= hi.z; ++k)
        for (int j = lo.y; j <= hi.y; ++j)
            for (int i = lo.x; i <= hi.x; ++i) labels.labels[labels.grid.index(i, j, k)] = id;
}

class MoreLabelsTest : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = test::scratchDir(std::string("MoreLabelsTest-") +
                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        files_ = test::writePhantomFiles(dir_);
        // The phantom's grid: 48^3 voxels of 1 mm, voxel i at world i - 23.5 mm.
        // lesions.nii.gz: 16^3 voxels of 2 mm, voxel i at world 2 i - 15 mm, so that only its
        // own transform puts its labels where they are. 1 and 2 are phantom ids too; 20 is not.
        io::LabelMap lesions;
        lesions.grid.dims = glm::ivec3(16);
        lesions.grid.worldFromVoxel = glm::dmat4(2.0);
        lesions.grid.worldFromVoxel[3] = glm::dvec4(-15.0, -15.0, -15.0, 1.0);
        lesions.labels.assign(lesions.grid.voxelCount(), 0);
        fillBox(lesions, glm::ivec3(2), glm::ivec3(5), 1);   // world -12 .. -4 mm
        fillBox(lesions, glm::ivec3(10), glm::ivec3(13), 2); // world 4 .. 12 mm
        fillBox(lesions, {10, 2, 2}, {13, 5, 5}, 20);        // x 4 .. 12, y and z -12 .. -4
        lesions_ = dir_ / "lesions.nii.gz";
        test::writeLabelMapFile(lesions, lesions_);
        std::ofstream(dir_ / "lesions.nii.txt") << "1 Lesion\n2 skin\n20 Tumour\n";

        // patch.nii.gz: on the phantom's grid, no table; its 1 lies over the lesion's.
        io::LabelMap patch;
        patch.grid = io::makePhantom(48).labels.grid;
        patch.labels.assign(patch.grid.voxelCount(), 0);
        fillBox(patch, glm::ivec3(14), glm::ivec3(17), 1);
        patch_ = dir_ / "patch.nii.gz";
        test::writeLabelMapFile(patch, patch_);

        spec_.volume = files_.volume;
        spec_.labels = files_.labels;
        spec_.render.size = {32, 32};
    }

    /// The label of the merged map at voxel `v` of the phantom's grid.
    static std::uint16_t at(const scene::Scene& scene, glm::ivec3 v)
    {
        return scene.labelMap->labels[scene.labelMap->grid.index(v.x, v.y, v.z)];
    }

    fs::path dir_;
    test::PhantomFiles files_;
    fs::path lesions_;
    fs::path patch_;
    scene::SceneSpec spec_;
};

TEST_F(MoreLabelsTest, FurtherMapsAreResampledThroughTheirOwnTransformsOntoTheFirstsGrid)
{
    spec_.moreLabels = {lesions_, patch_};
    const scene::Scene built = scene::build(spec_);
    ASSERT_TRUE(built.labelMap);
    const io::LabelMap first = io::readLabelMap(files_.labels);
    EXPECT_TRUE(built.labelMap->grid.dims == first.grid.dims &&
                built.labelMap->grid.worldFromVoxel == first.grid.worldFromVoxel)
        << "the first map's grid";
    // The ids of every map: phantom 1..9, lesions 1, 2, 20, patch 1. Colliding ids take the next
    // ids above 20, in order: lesions 1 -> 21, 2 -> 22; patch 1 -> 23.
    EXPECT_EQ(at(built, glm::ivec3(13)), 21) << "world -10.5 mm: lesion 1";
    EXPECT_EQ(at(built, glm::ivec3(31)), 22) << "world 7.5 mm: lesion 2";
    EXPECT_EQ(at(built, {31, 16, 16}), 20) << "lesion 20 keeps its id";
    EXPECT_EQ(at(built, glm::ivec3(15)), 23) << "patch 1 over lesion 1";
    EXPECT_EQ(at(built, glm::ivec3(24)), first.labels[first.grid.index(24, 24, 24)])
        << "where no further map has a label, the first map's";
    // World -12 .. -4 mm is phantom voxels 12 .. 19 (8 along each axis); the patch covers 4^3.
    const auto count = [&](std::uint16_t id) {
        return std::count(built.labelMap->labels.begin(), built.labelMap->labels.end(), id);
    };
    EXPECT_EQ(count(21), 8 * 8 * 8 - 4 * 4 * 4);
    EXPECT_EQ(count(23), 4 * 4 * 4);
    EXPECT_EQ(count(20), 8 * 8 * 8);

    ASSERT_EQ(built.labelSources.size(), 3u);
    EXPECT_EQ(built.labelSources[0].path, files_.labels);
    EXPECT_EQ(built.labelSources[0].labelCount, 9u);
    EXPECT_EQ(built.labelSources[0].mergedIds.at(8), 8);
    EXPECT_EQ(built.labelSources[1].path, lesions_);
    EXPECT_EQ(built.labelSources[1].labelCount, 3u);
    const std::map<std::uint16_t, std::uint16_t> lesionIds{{1, 21}, {2, 22}, {20, 20}};
    EXPECT_EQ(built.labelSources[1].mergedIds, lesionIds);
    EXPECT_EQ(built.labelSources[2].mergedIds, (std::map<std::uint16_t, std::uint16_t>{{1, 23}}));

    const std::vector<std::string> expected{
        lesions_.string() + ": labels 1,2 are 21,22 here (ids already used by " +
            files_.labels.string() + ")",
        patch_.string() + ": label 1 is 23 here (ids already used by " + files_.labels.string() +
            ")"};
    EXPECT_EQ(built.warnings, expected);
}

TEST_F(MoreLabelsTest, RenumberedLabelsKeepTheirNamesAndAmbiguousNamesTheFileStem)
{
    spec_.moreLabels = {lesions_, patch_};
    const scene::Scene built = scene::build(spec_);
    ASSERT_TRUE(built.labelTable);
    const auto nameOf = [&](std::uint16_t id) {
        const auto found = built.labelTable->entries.find(id);
        return found == built.labelTable->entries.end() ? std::string("(none)")
                                                        : found->second.name;
    };
    EXPECT_EQ(nameOf(8), "Hippocampus_L") << "the first map's names stay";
    EXPECT_EQ(nameOf(21), "Lesion");
    EXPECT_EQ(nameOf(22), "lesions: skin") << "\"Skin\" names phantom label 1 (case aside)";
    EXPECT_EQ(nameOf(20), "Tumour");
    EXPECT_EQ(nameOf(23), "patch: label 1") << "a renumbered label without a name";
}

TEST_F(MoreLabelsTest, AClipObjectTagsAndFadingOfARenumberedLabelBuild)
{
    spec_.moreLabels = {lesions_};
    spec_.clip.objects = {scene::ClipObjectSpec::ofLabels({21})};
    spec_.clip.technique = render::ClipTechnique::VoxelBinary;
    spec_.tags.enabled = true;
    spec_.tags.labels = {8, 20, 22};
    spec_.fade.labels = {22};
    spec_.fade.resolution = 48;
    const scene::Scene built = scene::build(spec_);
    ASSERT_EQ(built.clips.objects.size(), 1u);
    const io::Mesh& mesh = *built.clips.objects[0].mesh;
    ASSERT_FALSE(mesh.positions.empty());
    glm::vec3 lo(1e9f), hi(-1e9f);
    for (const glm::vec3& p : mesh.positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
    // The lesion's box, world -12 .. -4 mm (its surface a little inside, smoothed).
    EXPECT_TRUE(glm::all(glm::greaterThan(lo, glm::vec3(-13.0f))) &&
                glm::all(glm::lessThan(hi, glm::vec3(-3.0f))))
        << lo.x << "," << lo.y << "," << lo.z << " .. " << hi.x << "," << hi.y << "," << hi.z;
    EXPECT_TRUE(built.clips.objects[0].volume);
    ASSERT_EQ(built.tags.styles.size(), 3u);
    EXPECT_EQ(built.tags.styles[1].name, "Tumour");
    EXPECT_EQ(built.tags.styles[2].name, "lesions: skin");
    EXPECT_FALSE(built.fade.empty());
    // Without the lesions the merged id is not there.
    spec_.moreLabels.clear();
    spec_.tags = {};
    spec_.fade = {};
    EXPECT_THROW(scene::build(spec_), Error);
}

TEST_F(MoreLabelsTest, TheFirstMapAloneIsTheSameObjectAsBefore)
{
    scene::SceneBuilder builder;
    const scene::Scene alone = builder.build(spec_);
    const io::LabelMap read = io::readLabelMap(files_.labels);
    ASSERT_TRUE(alone.labelMap);
    EXPECT_EQ(alone.labelMap->labels, read.labels);
    EXPECT_EQ(alone.labelTable->entries.size(), 9u);
    ASSERT_EQ(alone.labelSources.size(), 1u);
    EXPECT_EQ(alone.labelSources[0].mergedIds.size(), 9u);
    EXPECT_TRUE(alone.warnings.empty());

    scene::SceneSpec more = spec_;
    more.moreLabels = {lesions_};
    const scene::Scene merged = builder.build(more);
    EXPECT_NE(merged.labelMap, alone.labelMap);
    EXPECT_EQ(alone.labelMap->labels, read.labels) << "the first map is not written over";
    EXPECT_EQ(builder.counts().labelReads, 2);
    EXPECT_EQ(builder.counts().labelMerges, 1);

    // A new camera merges nothing again; dropping the further map gives the first map back.
    more.camera.azimuthDeg = 40.0;
    EXPECT_EQ(builder.build(more).labelMap, merged.labelMap);
    EXPECT_EQ(builder.counts().labelMerges, 1);
    const scene::Scene again = builder.build(spec_);
    EXPECT_EQ(again.labelMap, alone.labelMap) << "the same object, not a merge of one";
    EXPECT_EQ(builder.counts().labelReads, 2);
    EXPECT_EQ(builder.counts().labelMerges, 1);
    EXPECT_EQ(again.labelTable->entries.size(), 9u);
    EXPECT_TRUE(again.warnings.empty());

    // A second further map reads only itself.
    more.moreLabels = {lesions_, patch_};
    builder.build(more);
    EXPECT_EQ(builder.counts().labelReads, 4) << "lesions again (dropped before), then patch";
    more.moreLabels = {lesions_};
    builder.build(more);
    EXPECT_EQ(builder.counts().labelReads, 4);
    EXPECT_EQ(builder.counts().labelMerges, 3);
}

TEST_F(MoreLabelsTest, MergingIsAStageOfTheBuild)
{
    spec_.moreLabels = {lesions_, patch_};
    std::vector<std::string> stages;
    scene::Progress progress;
    progress.report = [&](std::string_view stage, double) { stages.emplace_back(stage); };
    scene::build(spec_, progress);
    for (const std::string stage : {"reading the label map", "reading label map 2 of 3",
                                    "reading label map 3 of 3", "merging the label maps"})
        EXPECT_NE(std::find(stages.begin(), stages.end(), stage), stages.end()) << stage;
}

TEST_F(MoreLabelsTest, BadFurtherMapsAreSpecErrorsNamingThem)
{
    const auto errorOf = [](const scene::SceneSpec& spec) -> std::pair<std::string, std::string> {
        try {
            scene::build(spec);
        } catch (const scene::SpecError& e) {
            return {e.field(), e.what()};
        } catch (const std::exception& e) {
            return {"not a SpecError", e.what()};
        }
        return {"accepted", ""};
    };
    io::LabelMap far;
    far.grid.dims = glm::ivec3(8);
    far.grid.worldFromVoxel[3] = glm::dvec4(500.0, 0.0, 0.0, 1.0);
    far.labels.assign(far.grid.voxelCount(), 1);
    test::writeLabelMapFile(far, dir_ / "far.nii.gz");
    spec_.moreLabels = {lesions_, dir_ / "far.nii.gz"};
    const auto [field, message] = errorOf(spec_);
    EXPECT_EQ(field, "more_labels[1]");
    EXPECT_NE(message.find("far.nii.gz: the label map's grid"), std::string::npos) << message;
    EXPECT_NE(message.find("does not overlap the volume"), std::string::npos) << message;

    // Overlapping the volume, but with its labels off the first map's grid: a warning.
    io::LabelMap edge;
    edge.grid.dims = glm::ivec3(8);
    edge.grid.worldFromVoxel = glm::dmat4(2.0);
    edge.grid.worldFromVoxel[3] = glm::dvec4(20.0, 20.0, 20.0, 1.0);
    edge.labels.assign(edge.grid.voxelCount(), 0);
    fillBox(edge, glm::ivec3(6), glm::ivec3(7), 30);
    test::writeLabelMapFile(edge, dir_ / "edge.nii.gz");
    scene::SceneSpec offGrid = spec_;
    offGrid.moreLabels = {dir_ / "edge.nii.gz"};
    const scene::Scene built = scene::build(offGrid);
    ASSERT_EQ(built.warnings.size(), 1u);
    EXPECT_EQ(built.warnings[0], (dir_ / "edge.nii.gz").string() +
                                     ": none of its labels lies on the grid of " +
                                     files_.labels.string() + " (the first label map)");

    scene::SceneSpec noFirst = spec_;
    noFirst.labels.clear();
    noFirst.moreLabels = {lesions_};
    EXPECT_EQ(errorOf(noFirst).first, "more_labels");
}

} // namespace
