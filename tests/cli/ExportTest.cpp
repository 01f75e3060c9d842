// 3D Slicer segmentations, colour tables, the exports and further label maps (--add-labels),
// through the binary.

#include "CliRun.h"
#include "ImageCompare.h"
#include "TestData.h"

#include "volclip/io/Image.h"
#include "volclip/io/ImageWriter.h"
#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/Mesh.h"
#include "volclip/io/Phantom.h"
#include "volclip/io/SlicerSegmentation.h"
#include "volclip/segmentation/ClipField.h"
#include "volclip/segmentation/Resample.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

namespace fs = std::filesystem;
namespace io = volclip::io;
namespace test = volclip::test;

namespace {

using test::CliRun;
using test::readText;
using test::runVolclip;

void expectOk(const CliRun& run)
{
    EXPECT_EQ(run.exitCode, 0) << run.err;
}

/// Exit 2 and one line on stderr that names `file` and says `problem`.
void expectOneLineError(const CliRun& run, const std::string& file, const std::string& problem)
{
    EXPECT_EQ(run.exitCode, 2) << run.err;
    EXPECT_NE(run.err.find(file), std::string::npos) << run.err;
    EXPECT_NE(run.err.find(problem), std::string::npos) << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
}

io::RawImage rawOf(const io::LabelMap& labels)
{
    io::RawImage raw;
    raw.grid = labels.grid;
    raw.type = io::ScalarType::UInt16;
    raw.bytes.resize(labels.labels.size() * 2);
    std::memcpy(raw.bytes.data(), labels.labels.data(), raw.bytes.size());
    return raw;
}

/// The phantom's volume (v.nii.gz), its labels (l.nii.gz, names and colours in l.ctbl) and the
/// same labels as a 3D Slicer segmentation (s.seg.nrrd).
io::Phantom writePhantom(const fs::path& dir)
{
    io::Phantom phantom = io::makePhantom(32);
    io::RawImage volume;
    volume.grid = phantom.volume.grid;
    volume.type = io::ScalarType::UInt16;
    volume.bytes.resize(phantom.volume.stored.size() * 2);
    std::memcpy(volume.bytes.data(), phantom.volume.stored.data(), volume.bytes.size());
    volume.slope = phantom.volume.scale;
    volume.intercept = phantom.volume.offset;
    io::writeImage(volume, dir / "v.nii.gz");
    io::writeImage(rawOf(phantom.labels), dir / "l.nii.gz");
    io::writeColourTable(phantom.table, dir / "l.ctbl");
    io::writeSlicerSegmentation(phantom.labels, phantom.table, dir / "s.seg.nrrd");
    return phantom;
}

std::string ctblName(std::string name)
{
    for (char& c : name)
        if (c == ' ') c = '_';
    return name;
}

} // namespace

TEST(ExportCliTest, SegmentationIsALabelMapEverywhere)
{
    const fs::path dir = test::scratchDir("export-seg-everywhere");
    const io::Phantom phantom = writePhantom(dir);
    const std::vector<std::uint16_t> ids = phantom.labels.distinctLabels();

    const CliRun info = runVolclip(dir, "info --json s.seg.nrrd");
    expectOk(info);
    const nlohmann::json json = nlohmann::json::parse(info.out);
    EXPECT_EQ(json["dims"], nlohmann::json({32, 32, 32}));
    EXPECT_EQ(json["labels"], ids.size());
    ASSERT_EQ(json["segments"].size(), ids.size());
    const nlohmann::json& first = json["segments"][0];
    const io::LabelEntry& entry = phantom.table.entries.at(ids[0]);
    EXPECT_EQ(first["id"], ids[0]);
    EXPECT_EQ(first["name"], entry.name);
    EXPECT_EQ(first["colour"], nlohmann::json({entry.colour.r, entry.colour.g, entry.colour.b}));
    EXPECT_EQ(json["label_names"][std::to_string(ids[0])], entry.name);
    const CliRun text = runVolclip(dir, "info s.seg.nrrd");
    expectOk(text);
    EXPECT_NE(text.out.find("segments    " + std::to_string(ids.size()) + " in 1 layer(s)"),
              std::string::npos)
        << text.out;

    // Tags from the segmentation's own names and colours render as the same labels in NIfTI
    // with their Slicer colour table beside them.
    const std::string common = "render --volume v.nii.gz --tags on --untagged hidden --size 64x64 ";
    expectOk(runVolclip(dir, common + "--labels s.seg.nrrd --output seg.png"));
    expectOk(runVolclip(dir, common + "--labels l.nii.gz --output nifti.png"));
    expectOk(runVolclip(dir, "render --volume v.nii.gz --size 64x64 --output plain.png"));
    const io::Image seg = io::readPng(dir / "seg.png");
    EXPECT_EQ(seg.rgba, io::readPng(dir / "nifti.png").rgba);
    EXPECT_NE(seg.rgba, io::readPng(dir / "plain.png").rgba);

    // Selection by segment name, and clipping by segment ID.
    const CliRun mesh =
        runVolclip(dir, "mesh --labels s.seg.nrrd --names '" + entry.name + "' --output m.stl");
    expectOk(mesh);
    expectOk(runVolclip(dir, "render --volume v.nii.gz --labels s.seg.nrrd --clip-labels " +
                                 std::to_string(ids[0]) + " --size 64x64 --output clip.png"));
}

TEST(ExportCliTest, ResampledLabelMapsReadBackOnTheirGridInEveryFormat)
{
    const fs::path dir = test::scratchDir("export-labels");
    const io::Phantom phantom = writePhantom(dir);
    const io::Grid grid = volclip::segmentation::gridWithResolution(phantom.volume.grid, 20);
    const io::LabelMap expected = volclip::segmentation::resampleNearest(phantom.labels, grid);
    ASSERT_EQ(expected.grid.dims, glm::ivec3(20));
    for (const std::string output : {"r.nrrd", "r.nhdr", "r.nii.gz", "r.nii", "r.seg.nrrd"}) {
        SCOPED_TRACE(output);
        fs::remove(dir / "r.ctbl");
        const CliRun run = runVolclip(dir, "export labels --labels s.seg.nrrd --like v.nii.gz "
                                           "--resolution 20 --output " +
                                               output);
        expectOk(run);
        const io::LabelMap back = io::readLabelMap(dir / output);
        EXPECT_EQ(back.grid.dims, grid.dims);
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 3; ++r)
                EXPECT_NEAR(back.grid.worldFromVoxel[c][r], grid.worldFromVoxel[c][r], 1e-5);
        EXPECT_EQ(back.labels, expected.labels);
        // Names and colours: beside the image, or in the segmentation's header.
        const auto table = io::findLabelTableBeside(dir / output);
        ASSERT_TRUE(table);
        const std::uint16_t id = expected.distinctLabels().back();
        EXPECT_EQ(ctblName(table->entries.at(id).name),
                  ctblName(phantom.table.entries.at(id).name));
        EXPECT_EQ(table->entries.at(id).colour, phantom.table.entries.at(id).colour);
        EXPECT_EQ(fs::exists(dir / "r.ctbl"), output != "r.seg.nrrd");
    }
    // --ids keeps those labels only; without --like the label map's own grid.
    const std::uint16_t keep = phantom.labels.distinctLabels().front();
    expectOk(runVolclip(dir, "export labels --labels l.nii.gz --ids " + std::to_string(keep) +
                                 " --output one.nrrd"));
    const io::LabelMap one = io::readLabelMap(dir / "one.nrrd");
    ASSERT_EQ(one.labels.size(), phantom.labels.labels.size());
    for (std::size_t i = 0; i < one.labels.size(); ++i)
        ASSERT_EQ(one.labels[i], phantom.labels.labels[i] == keep ? keep : 0) << i;
}

TEST(ExportCliTest, TagVolumeHoldsTheRenderersTagsAndTheirColours)
{
    const fs::path dir = test::scratchDir("export-tags");
    const io::Phantom phantom = writePhantom(dir);
    const std::vector<std::uint16_t> ids = phantom.labels.distinctLabels();
    ASSERT_GE(ids.size(), 3u);
    const std::uint16_t a = ids[1], b = ids[2];
    const CliRun run =
        runVolclip(dir, "export tags --volume v.nii.gz --labels s.seg.nrrd --tag-labels " +
                            std::to_string(a) + "," + std::to_string(b) + " --tag-colour " +
                            std::to_string(b) + "=#ff0000 --output t.nii.gz");
    expectOk(run);
    const io::LabelMap tags = io::readLabelMap(dir / "t.nii.gz");
    EXPECT_EQ(tags.grid.dims, phantom.volume.grid.dims);
    ASSERT_EQ(tags.labels.size(), phantom.labels.labels.size());
    std::size_t tagged = 0;
    for (std::size_t i = 0; i < tags.labels.size(); ++i) {
        const std::uint16_t label = phantom.labels.labels[i];
        ASSERT_EQ(tags.labels[i], label == a ? 1 : label == b ? 2 : 0) << i;
        tagged += tags.labels[i] != 0;
    }
    EXPECT_GT(tagged, 0u);
    const io::LabelTable table = io::readLabelTable(dir / "t.ctbl");
    ASSERT_EQ(table.entries.size(), 2u);
    EXPECT_EQ(ctblName(table.entries.at(1).name), ctblName(phantom.table.entries.at(a).name));
    EXPECT_EQ(table.entries.at(1).colour, phantom.table.entries.at(a).colour);
    EXPECT_EQ(table.entries.at(2).colour, glm::u8vec3(255, 0, 0));
    // info finds the table beside the tag volume.
    const CliRun info = runVolclip(dir, "info --json t.nii.gz");
    expectOk(info);
    EXPECT_EQ(nlohmann::json::parse(info.out)["label_names"]["2"],
              ctblName(phantom.table.entries.at(b).name));
}

TEST(ExportCliTest, VoxelizeWritesNrrdWithTheNiftisValues)
{
    const fs::path dir = test::scratchDir("export-voxelize");
    const io::Phantom phantom = writePhantom(dir);
    const std::string id = std::to_string(phantom.labels.distinctLabels().back());
    for (const std::string output : {"c.nii.gz", "c.nrrd"})
        expectOk(runVolclip(dir, "voxelize --labels s.seg.nrrd --ids " + id +
                                     " --like v.nii.gz --kind distance --output " + output));
    const io::RawImage nifti = io::readImage(dir / "c.nii.gz");
    const io::RawImage nrrd = io::readImage(dir / "c.nrrd");
    EXPECT_EQ(nrrd.format, io::ImageFormat::Nrrd);
    EXPECT_EQ(nrrd.grid.dims, phantom.volume.grid.dims);
    EXPECT_EQ(nrrd.bytes, nifti.bytes);
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 3; ++r)
            EXPECT_NEAR(nrrd.grid.worldFromVoxel[c][r], phantom.volume.grid.worldFromVoxel[c][r],
                        1e-9);
}

TEST(ExportCliTest, MeshOfTwoLabelsIsColouredByTheLabelItBounds)
{
    const fs::path dir = test::scratchDir("export-mesh-colours");
    // Two boxes side by side along x: label 1 red for x in 4..11, label 2 blue for x in 12..19.
    io::LabelMap labels;
    labels.grid.dims = glm::ivec3(24);
    labels.labels.assign(labels.grid.voxelCount(), 0);
    for (int k = 4; k < 20; ++k)
        for (int j = 4; j < 20; ++j)
            for (int i = 4; i < 20; ++i) labels.labels[labels.grid.index(i, j, k)] = i < 12 ? 1 : 2;
    io::writeImage(rawOf(labels), dir / "two.nii.gz");
    io::LabelTable table;
    table.entries[1] = {"left", glm::u8vec3(255, 0, 0), true};
    table.entries[2] = {"right", glm::u8vec3(0, 0, 255), true};
    io::writeColourTable(table, dir / "two.ctbl");

    for (const std::string output : {"m.ply", "m.stl", "m.obj", "m.off"})
        expectOk(runVolclip(dir, "mesh --labels two.nii.gz --ids 1,2 --output " + output));

    // PLY: per face, count (1), three int32 corners, red green blue.
    const std::string ply = readText(dir / "m.ply");
    const std::size_t end = ply.find("end_header\n") + 11;
    const io::Mesh mesh = io::readMesh(dir / "m.ply");
    ASSERT_GT(mesh.triangles.size(), 100u);
    std::size_t red = 0, blue = 0, wrong = 0;
    const std::size_t faces = end + mesh.positions.size() * 15;
    ASSERT_EQ(ply.size(), faces + mesh.triangles.size() * 16);
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
        const glm::uvec3 tri = mesh.triangles[t];
        const float x =
            (mesh.positions[tri.x].x + mesh.positions[tri.y].x + mesh.positions[tri.z].x) / 3;
        const unsigned char r = static_cast<unsigned char>(ply[faces + 16 * t + 13]);
        const unsigned char bl = static_cast<unsigned char>(ply[faces + 16 * t + 15]);
        if (x < 10.5f) (r == 255 && bl == 0 ? red : wrong) += 1;
        if (x > 12.5f) (r == 0 && bl == 255 ? blue : wrong) += 1;
    }
    EXPECT_GT(red, 50u);
    EXPECT_GT(blue, 50u);
    EXPECT_EQ(wrong, 0u);

    // STL: every facet has a valid VisCAM colour, red or blue.
    const std::string stl = readText(dir / "m.stl");
    std::size_t valid = 0, redFacets = 0;
    const std::size_t facets = stl.size() >= 84 ? (stl.size() - 84) / 50 : 0;
    for (std::size_t f = 0; f < facets; ++f) {
        const std::size_t at = 84 + 50 * f + 48;
        const unsigned attribute = unsigned(static_cast<unsigned char>(stl[at])) |
                                   unsigned(static_cast<unsigned char>(stl[at + 1])) << 8;
        valid += attribute == (0x8000u | 31u << 10) || attribute == (0x8000u | 31u);
        redFacets += attribute == (0x8000u | 31u << 10);
    }
    EXPECT_EQ(valid, facets);
    EXPECT_GT(redFacets, 0u);
    EXPECT_LT(redFacets, facets);
    EXPECT_EQ(io::readMesh(dir / "m.stl").triangles.size(), facets);

    // OBJ with its materials, OFF as COFF, both readable.
    const std::string mtl = readText(dir / "m.mtl");
    EXPECT_NE(mtl.find("newmtl left\nKa 0 0 0\nKd 1 0 0\n"), std::string::npos) << mtl;
    EXPECT_NE(mtl.find("newmtl right\nKa 0 0 0\nKd 0 0 1\n"), std::string::npos) << mtl;
    EXPECT_EQ(io::readMesh(dir / "m.obj").triangles.size(), mesh.triangles.size());
    EXPECT_EQ(readText(dir / "m.off").rfind("COFF\n", 0), 0u);
    EXPECT_EQ(io::readMesh(dir / "m.off").triangles.size(), mesh.triangles.size());

    // --colours off: plain files as before.
    expectOk(
        runVolclip(dir, "mesh --labels two.nii.gz --ids 1,2 --colours off --output plain.ply"));
    EXPECT_EQ(readText(dir / "plain.ply").find("red"), std::string::npos);
}

TEST(ExportCliTest, BadSegmentationsAndUnwritableOutputsAreExit2AndWriteNothing)
{
    const fs::path dir = test::scratchDir("export-bad");
    writePhantom(dir);
    const auto write = [&](const std::string& name, const std::string& kinds,
                           const std::string& keys) {
        std::string header =
            "NRRD0004\ntype: unsigned char\ndimension: 4\nspace: left-posterior-superior\n"
            "sizes: 2 2 2 2\nspace directions: none (1,0,0) (0,1,0) (0,0,1)\n"
            "kinds: " +
            kinds + "\nencoding: raw\nspace origin: (0,0,0)\n" + keys + "\n";
        header += std::string(16, '\0');
        header[header.size() - 16] = 1;
        std::ofstream(dir / name, std::ios::binary) << header;
    };
    const std::string twoSegments = "Segment0_ID:=a\nSegment0_LabelValue:=1\nSegment0_Layer:=0\n"
                                    "Segment1_ID:=b\nSegment1_LabelValue:=1\nSegment1_Layer:=1\n";
    write("dup.seg.nrrd", "list domain domain domain",
          "Segment0_ID:=a\nSegment0_LabelValue:=1\nSegment0_Layer:=0\n"
          "Segment1_ID:=b\nSegment1_LabelValue:=1\nSegment1_Layer:=0\n");
    write("nolabel.seg.nrrd", "list domain domain domain",
          "Segment0_ID:=a\nSegment0_LabelValue:=1\nSegment0_Layer:=0\nSegment1_ID:=b\nSegment1_"
          "Layer:=1\n");
    write("kinds.seg.nrrd", "domain domain domain domain", twoSegments);
    write("good.seg.nrrd", "list domain domain domain", twoSegments);
    expectOk(runVolclip(dir, "info good.seg.nrrd"));

    for (const auto& [file, problem] : std::vector<std::pair<std::string, std::string>>{
             {"dup.seg.nrrd", "is also Segment0's"},
             {"nolabel.seg.nrrd", "Segment1_LabelValue is missing"},
             {"kinds.seg.nrrd", "axis kinds"}}) {
        SCOPED_TRACE(file);
        expectOneLineError(runVolclip(dir, "info " + file), file, problem);
        expectOneLineError(runVolclip(dir, "render --volume v.nii.gz --labels " + file +
                                               " --tags on --size 32x32 --output r.png"),
                           file, problem);
        expectOneLineError(runVolclip(dir, "mesh --labels " + file + " --ids 1 --output m.ply"),
                           file, problem);
        expectOneLineError(runVolclip(dir, "export labels --labels " + file + " --output o.nrrd"),
                           file, problem);
    }
    EXPECT_FALSE(fs::exists(dir / "r.png"));
    EXPECT_FALSE(fs::exists(dir / "m.ply"));
    EXPECT_FALSE(fs::exists(dir / "o.nrrd"));
    EXPECT_FALSE(fs::exists(dir / "o.ctbl"));

    // /proc takes no new files, even from root.
    for (const std::string command :
         {"export labels --labels s.seg.nrrd --output /proc/volclip-o.nrrd",
          "export tags --volume v.nii.gz --labels l.nii.gz --output /proc/volclip-o.nii.gz",
          "voxelize --labels l.nii.gz --ids 1 --like v.nii.gz --output /proc/volclip-o.nhdr",
          "mesh --labels l.nii.gz --ids 1 --output /proc/volclip-o.obj"}) {
        SCOPED_TRACE(command);
        expectOneLineError(runVolclip(dir, command), "/proc/volclip-o", "cannot write");
    }
    for (const std::string left :
         {"volclip-o.nrrd", "volclip-o.ctbl", "volclip-o.mtl", "volclip-o.raw.gz"})
        EXPECT_FALSE(fs::exists(fs::path("/proc") / left)) << left;
    expectOneLineError(runVolclip(dir, "export labels --labels l.nii.gz --output o.png"), "o.png",
                       "must end in");
    expectOneLineError(
        runVolclip(dir, "export tags --labels l.nii.gz --volume v.nii.gz --output t.seg.nrrd"),
        "t.seg.nrrd", ".nii");
    EXPECT_EQ(runVolclip(dir, "export").exitCode, 2);
    expectOk(runVolclip(dir, "export labels --help"));
    expectOk(runVolclip(dir, "export tags --help"));
}

TEST(ExportCliTest, InfoJsonOfLatin1NamesIsValidJson)
{
    const fs::path dir = test::scratchDir("export-latin1");
    io::Phantom phantom = io::makePhantom(16);
    const std::uint16_t id = phantom.labels.distinctLabels().front();
    // "Gyrus" with a Latin-1 e-acute (0xe9): not UTF-8, as older tools write it.
    phantom.table.entries[id].name = "Gyr\xe9us";
    io::writeSlicerSegmentation(phantom.labels, phantom.table, dir / "s.seg.nrrd");
    const CliRun info = runVolclip(dir, "info --json s.seg.nrrd");
    expectOk(info);
    const nlohmann::json json = nlohmann::json::parse(info.out, nullptr, false);
    ASSERT_FALSE(json.is_discarded()) << info.out;
    // Invalid UTF-8 becomes U+FFFD.
    int found = 0;
    for (const nlohmann::json& segment : json["segments"])
        found += segment["name"] == "Gyr\xef\xbf\xbdus";
    EXPECT_EQ(found, 1) << info.out;
    EXPECT_EQ(json["label_names"][std::to_string(id)], "Gyr\xef\xbf\xbdus");
}

TEST(ExportCliTest, OutputsThatAreInputsAreRefusedAndLeftAlone)
{
    const fs::path dir = test::scratchDir("export-inputs");
    writePhantom(dir);
    const std::string labels = readText(dir / "l.nii.gz");
    const std::string table = readText(dir / "l.ctbl");
    const std::string volume = readText(dir / "v.nii.gz");
    // The output itself, and the colour table written beside it (l.nrrd -> l.ctbl, read as the
    // table beside l.nii.gz or given with --label-table).
    expectOneLineError(runVolclip(dir, "export labels --labels l.nii.gz --output l.nii.gz"),
                       "l.nii.gz", "is an input of this command");
    expectOneLineError(runVolclip(dir, "export labels --labels l.nii.gz --output l.nrrd"), "l.ctbl",
                       "is an input of this command");
    expectOneLineError(runVolclip(dir, "export labels --labels s.seg.nrrd --label-table l.ctbl "
                                       "--output l.nhdr"),
                       "l.ctbl", "is an input of this command");
    expectOneLineError(
        runVolclip(dir, "export labels --labels l.nii.gz --like v.nii.gz --output v.nii.gz"),
        "v.nii.gz", "is an input of this command");
    expectOneLineError(
        runVolclip(dir, "export tags --volume v.nii.gz --labels l.nii.gz --output l.nii"), "l.ctbl",
        "is an input of this command");
    expectOneLineError(
        runVolclip(dir, "voxelize --labels l.nii.gz --ids 1 --like v.nii.gz --output v.nii.gz"),
        "v.nii.gz", "is an input of this command");
    // mesh X.obj writes X.mtl.
    std::ofstream(dir / "l.mtl") << "1 one\n";
    expectOneLineError(
        runVolclip(dir, "mesh --labels l.nii.gz --ids 1 --label-table l.mtl --output l.obj"),
        "l.mtl", "is an input of this command");
    EXPECT_EQ(readText(dir / "l.nii.gz"), labels);
    EXPECT_EQ(readText(dir / "l.ctbl"), table);
    EXPECT_EQ(readText(dir / "v.nii.gz"), volume);
    EXPECT_FALSE(fs::exists(dir / "l.nrrd"));
    EXPECT_FALSE(fs::exists(dir / "l.nhdr"));
    EXPECT_FALSE(fs::exists(dir / "l.raw.gz"));
    EXPECT_FALSE(fs::exists(dir / "l.nii"));
    EXPECT_FALSE(fs::exists(dir / "l.obj"));
    // Another name is fine.
    expectOk(runVolclip(dir, "export labels --labels l.nii.gz --output o.nrrd"));
    EXPECT_TRUE(fs::exists(dir / "o.ctbl"));
}

TEST(ExportCliTest, FailedNhdrExportLeavesNoDataFile)
{
    const fs::path dir = test::scratchDir("export-nhdr-fail");
    writePhantom(dir);
    // The colour table cannot be written where a folder has its name.
    fs::create_directory(dir / "o.ctbl");
    expectOneLineError(runVolclip(dir, "export labels --labels l.nii.gz --output o.nhdr"), "o.ctbl",
                       "cannot write");
    EXPECT_FALSE(fs::exists(dir / "o.nhdr"));
    EXPECT_FALSE(fs::exists(dir / "o.raw.gz"));
}

TEST(ExportCliTest, ObjWithABlankInItsNameGetsAnMtlWithout)
{
    const fs::path dir = test::scratchDir("export-obj-blank");
    writePhantom(dir);
    expectOk(runVolclip(dir, "mesh --labels l.nii.gz --ids 1 --smooth 0 --output 'my mesh.obj'"));
    EXPECT_TRUE(fs::exists(dir / "my_mesh.mtl"));
    EXPECT_FALSE(fs::exists(dir / "my mesh.mtl"));
    EXPECT_NE(readText(dir / "my mesh.obj").find("mtllib my_mesh.mtl\n"), std::string::npos);
}

TEST(LabelMapsCliTest, AddedLabelMapsAreMergedAndClipWithTheirNewIds)
{
    const fs::path dir = test::scratchDir("cli-add-labels");
    writePhantom(dir);
    // lesion.nii.gz: 2 mm voxels, its label 1 a box at world 2 .. 8 mm, where the phantom has
    // brain; 1 is a phantom id too, so it becomes 10.
    io::LabelMap lesion;
    lesion.grid.dims = glm::ivec3(8);
    lesion.grid.worldFromVoxel = glm::dmat4(2.0);
    lesion.grid.worldFromVoxel[3] = glm::dvec4(-7.0, -7.0, -7.0, 1.0);
    lesion.labels.assign(lesion.grid.voxelCount(), 0);
    for (int k = 5; k < 8; ++k)
        for (int j = 5; j < 8; ++j)
            for (int i = 5; i < 8; ++i) lesion.labels[lesion.grid.index(i, j, k)] = 1;
    io::writeImage(rawOf(lesion), dir / "lesion.nii.gz");

    const std::string scene = "render --volume v.nii.gz --size 64x64 --clip-mode probe "
                              "--labels l.nii.gz ";
    const CliRun added =
        runVolclip(dir, scene + "--add-labels lesion.nii.gz --clip-labels 10 --output lesion.png");
    expectOk(added);
    EXPECT_NE(added.err.find("warning: lesion.nii.gz: label 1 is 10 here (ids already used by "
                             "l.nii.gz)"),
              std::string::npos)
        << added.err;
    // Without the added map there is no label 10.
    expectOneLineError(runVolclip(dir, scene + "--clip-labels 10 --output none.png"), "10",
                       "not present");
    EXPECT_FALSE(fs::exists(dir / "none.png"));

    // The segmentation of the same labels over them: the left hippocampus 8 is its 8, now 17,
    // and clips as 8 does alone.
    expectOk(runVolclip(dir, scene + "--clip-labels 8 --output hippocampus.png"));
    const CliRun seg = runVolclip(
        dir, scene + "--add-labels s.seg.nrrd --clip-labels 17 --output hippocampus-seg.png");
    expectOk(seg);
    EXPECT_NE(seg.err.find("s.seg.nrrd: labels 1,2,3,4,5,6,7,8,9 are 10,11,12,13,14,15,16,17,18"),
              std::string::npos)
        << seg.err;
    const io::Image hippocampus = io::readPng(dir / "hippocampus.png");
    EXPECT_EQ(io::readPng(dir / "hippocampus-seg.png").rgba, hippocampus.rgba);
    const io::Image lesionImage = io::readPng(dir / "lesion.png");
    EXPECT_GT(test::coverage(lesionImage), 0.01);
    EXPECT_LT(test::coverageOverlap(lesionImage, hippocampus), 0.2)
        << "the lesion, not the hippocampus";

    expectOneLineError(runVolclip(dir, "render --volume v.nii.gz --add-labels lesion.nii.gz "
                                       "--size 32x32 --output a.png"),
                       "--add-labels", "--labels");
    lesion.grid.worldFromVoxel[3] = glm::dvec4(500.0, 0.0, 0.0, 1.0);
    io::writeImage(rawOf(lesion), dir / "far.nii.gz");
    expectOneLineError(
        runVolclip(dir, scene + "--add-labels far.nii.gz --clip-labels 8 --output a.png"),
        "--add-labels: far.nii.gz", "does not overlap the volume");
    EXPECT_FALSE(fs::exists(dir / "a.png"));
}
