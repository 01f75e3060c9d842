// Cortical surfaces through the binary: a FreeSurfer sphere written by nibabel in tkregister RAS
// with a volume-info footer (c_ras (5, -10, 8)) clips what --clip-shape clips at the
// scanner-RAS centre, and so does the same sphere as GZipBase64Binary GIfTI in scanner RAS;
// `info` describes surfaces; an open GIfTI patch is refused as a clip object.

#include "CliRun.h"
#include "ImageCompare.h"
#include "TestData.h"

#include "volclip/io/Image.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <string>

namespace fs = std::filesystem;
namespace io = volclip::io;
namespace test = volclip::test;

namespace {

fs::path writeSpheres(const std::string& name)
{
    const fs::path dir = test::scratchDir(name);
    const std::string command = "/usr/bin/python3 '" + std::string(VOLCLIP_NIBABEL_SURFACES) +
                                "' write '" + dir.string() + "' 2>&1";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return dir;
}

} // namespace

TEST(SurfaceCliTest, FreeSurferAndGiftiSpheresClipLikeTheShapeAtTheScannerCentre)
{
    VOLCLIP_REQUIRE_NIBABEL();
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    const fs::path dir = writeSpheres("SurfaceCliClip");
    const std::string common = "render --volume '" + ch2.string() +
                               "' --size 96x96 --azimuth 30 --elevation 20 --clip-mode probe ";
    const auto render = [&](const std::string& clip, const std::string& output) {
        const test::CliRun run = test::runVolclip(dir, common + clip + " --output " + output);
        EXPECT_EQ(run.exitCode, 0) << run.err;
        return io::readPng(dir / output);
    };
    const io::Image shape = render("--clip-shape sphere:5,-10,8,30", "shape.png");
    // The fine spheres (10242 vertices): the 642-vertex icosphere's facets lie up to 0.2 mm inside
    // the true sphere, which alone costs this picture's object PSNR about 3 dB (32.7 dB against
    // the shape: less than 35 dB, however well the mesh is read and placed).
    const io::Image surface = render("--clip-mesh lh.fine.sphere", "surface.png");
    const io::Image gifti = render("--clip-mesh sphere.fine.b64gz.surf.gii", "gifti.png");
    const io::Image unclipped = render("", "unclipped.png");
    EXPECT_GE(test::compareImages(surface, shape).psnrDb, 35.0);
    EXPECT_GE(test::compareImages(gifti, shape).psnrDb, 35.0);
    // The clip shows: without it the picture differs.
    EXPECT_LT(test::compareImages(unclipped, shape).psnrDb, 30.0);
}

TEST(SurfaceCliTest, InfoDescribesSurfacesAndAnOpenPatchIsRefusedAsAClipObject)
{
    VOLCLIP_REQUIRE_NIBABEL();
    const fs::path dir = writeSpheres("SurfaceCliInfo");
    const test::CliRun info = test::runVolclip(dir, "info --json lh.sphere");
    ASSERT_EQ(info.exitCode, 0) << info.err;
    const nlohmann::json json = nlohmann::json::parse(info.out);
    EXPECT_EQ(json["vertices"], 642);
    EXPECT_EQ(json["triangles"], 1280);
    EXPECT_EQ(json["closed"], true);
    EXPECT_EQ(json["manifold"], true);
    EXPECT_NEAR(json["bounds"][0][0].get<double>(), 5.0 - 30.0, 1e-3);
    EXPECT_NEAR(json["bounds"][1][1].get<double>(), -10.0 + 30.0, 1e-3);
    EXPECT_NE(json["space"].get<std::string>().find("volume-info footer"), std::string::npos);

    const test::CliRun text = test::runVolclip(dir, "info patch.surf.gii nofooter.sphere");
    EXPECT_EQ(text.exitCode, 0) << text.err;
    EXPECT_NE(text.out.find("closed      no"), std::string::npos) << text.out;
    EXPECT_NE(text.out.find("taken as scanner RAS"), std::string::npos) << text.out;

    const test::CliRun open =
        test::runVolclip(dir, "render --size 32x32 --clip-mesh patch.surf.gii --output open.png");
    EXPECT_EQ(open.exitCode, 2);
    EXPECT_NE(open.err.find("patch.surf.gii: mesh is not closed"), std::string::npos) << open.err;
    EXPECT_FALSE(fs::exists(dir / "open.png"));

    // Without a footer the surface is taken as scanner RAS, with a warning.
    const test::CliRun warned = test::runVolclip(
        dir, "render --size 32x32 --clip-mesh nofooter.sphere --output warned.png");
    EXPECT_EQ(warned.exitCode, 0) << warned.err;
    EXPECT_NE(warned.err.find("nofooter.sphere: FreeSurfer surface without a c_ras"),
              std::string::npos)
        << warned.err;
}
