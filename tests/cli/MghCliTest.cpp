// FreeSurfer MGH/MGZ through the binary: ch2 and aal written by nibabel as oblique .mgz render
// as their NIfTI twins do; .mgz written by voxelize and export labels read back in nibabel; an
// aseg-like .mgz named through FreeSurferColorLUT.txt.

#include "CliRun.h"
#include "ImageCompare.h"
#include "TestData.h"

#include "volclip/io/Image.h"
#include "volclip/io/ImageWriter.h"
#include "volclip/io/RawImage.h"

#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
namespace test = volclip::test;
namespace io = volclip::io;

namespace {

using test::CliRun;
using test::runPython;
using test::runVolclip;

void expectOk(const CliRun& run)
{
    EXPECT_EQ(run.exitCode, 0) << run.err;
}

/// nibabel writes `<name>.mgz` and `<name>.nii.gz` of `source` with one oblique affine: 20
/// degrees about (1, 2, 3), voxels 1 x 1.2 x 0.9 mm, c_ras away from 0.
std::string obliqueScript(const fs::path& source, const fs::path& base)
{
    return "import nibabel as nib, numpy as np\n"
           "src = nib.load('" +
           source.string() +
           "')\n"
           "data = np.asanyarray(src.dataobj)\n"
           "axis = np.array([1.0, 2.0, 3.0]); axis /= np.linalg.norm(axis)\n"
           "t = np.radians(20.0)\n"
           "k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], "
           "0]])\n"
           "rot = np.eye(3) + np.sin(t) * k + (1 - np.cos(t)) * k.dot(k)\n"
           "affine = np.eye(4)\n"
           "affine[:3, :3] = rot.dot(np.diag([1.0, 1.2, 0.9]))\n"
           "affine[:3, 3] = [-71.5, -120.25, -60.0]\n"
           "nib.save(nib.MGHImage(data, affine), '" +
           base.string() +
           ".mgz')\n"
           "nib.save(nib.Nifti1Image(data, affine), '" +
           base.string() + ".nii.gz')\n";
}

TEST(MghCliTest, ObliqueMgzFromNibabelRendersAsItsNiftiTwin)
{
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    VOLCLIP_REQUIRE_NIBABEL();
    const fs::path dir = test::scratchDir("cli-mgh-render");
    ASSERT_TRUE(runPython(dir, obliqueScript(ch2, dir / "ch2")));
    ASSERT_TRUE(runPython(dir, obliqueScript(aal, dir / "aal")));
    const std::string common = "render --size 64x64 --clip-shape sphere:0,0,0,40 ";
    for (const std::string ext : {".mgz", ".nii.gz"}) {
        expectOk(runVolclip(dir, common + "--volume ch2" + ext + " --labels aal" + ext +
                                     " --output both" + ext + ".png"));
        expectOk(runVolclip(dir, "render --size 64x64 --volume ch2" + ext + " --output ch2" + ext +
                                     ".png"));
    }
    for (const std::string name : {"both", "ch2"}) {
        const io::Image mgz = io::readPng(dir / (name + ".mgz.png"));
        const io::Image nifti = io::readPng(dir / (name + ".nii.gz.png"));
        test::ImageTolerance tolerance;
        tolerance.minPsnrDb = 60.0;
        EXPECT_TRUE(test::imagesClose("mgh-" + name, mgz, nifti, tolerance));
    }
}

TEST(MghCliTest, VoxelizeAndExportLabelsWriteMgzThatNibabelReads)
{
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    VOLCLIP_REQUIRE_NIBABEL();
    const fs::path dir = test::scratchDir("cli-mgh-write");
    expectOk(runVolclip(dir, "export labels --labels " + aal.string() +
                                 " --ids 37,38 --output hippo.mgz"));
    expectOk(runVolclip(dir, "voxelize --labels " + aal.string() + " --like " + aal.string() +
                                 " --ids 37 --output dist.mgz"));
    EXPECT_TRUE(fs::exists(dir / "hippo.ctbl"));
    for (const char* name : {"hippo.mgz", "dist.mgz"}) {
        SCOPED_TRACE(name);
        const io::RawImage read = io::readImage(dir / name);
        // nibabel's affine, shape and a checksum of the values.
        ASSERT_TRUE(runPython(
            dir, std::string("import nibabel as nib, numpy as np\n"
                             "img = nib.load('") +
                     (dir / name).string() +
                     "')\n"
                     "d = np.asanyarray(img.dataobj).astype(np.float64)\n"
                     "w = np.arange(d.size, dtype=np.float64).reshape(d.shape, order='F') % 97\n"
                     "open('" +
                     (dir / "nib.txt").string() +
                     "', 'w').write(' '.join(str(s) for s in d.shape) + '\\n' + "
                     "' '.join(repr(float(v)) for v in img.affine.ravel()) + '\\n' + "
                     "repr(float((d * w).sum())) + '\\n')\n"));
        std::ifstream in(dir / "nib.txt");
        int x = 0, y = 0, z = 0;
        in >> x >> y >> z;
        EXPECT_EQ(glm::ivec3(x, y, z), read.grid.dims);
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c) {
                double v = 0;
                in >> v;
                EXPECT_NEAR(v, read.grid.worldFromVoxel[c][r], 1e-4) << r << "," << c;
            }
        double nibabelSum = 0;
        in >> nibabelSum;
        double sum = 0;
        for (std::size_t i = 0; i < read.grid.voxelCount(); ++i)
            sum += read.value(i) * double(i % 97);
        EXPECT_NEAR(nibabelSum, sum, 1e-6 * std::max(1.0, std::abs(sum)));
        EXPECT_NE(sum, 0.0);
    }
    // The same grid as the NIfTI it came from.
    const io::RawImage source = io::readImage(aal);
    const io::RawImage hippo = io::readImage(dir / "hippo.mgz");
    EXPECT_EQ(hippo.grid.dims, source.grid.dims);
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            EXPECT_NEAR(hippo.grid.worldFromVoxel[c][r], source.grid.worldFromVoxel[c][r], 1e-4);
}

TEST(MghCliTest, AsegLikeMgzIsNamedByFreeSurferColorLut)
{
    const fs::path dir = test::scratchDir("cli-mgh-lut");
    const fs::path home = dir / "fs";
    fs::create_directories(home);
    std::ofstream(home / "FreeSurferColorLUT.txt")
        << "#No. Label Name:                            R   G   B   A\n\n"
           "0   Unknown                                 0   0   0   0\n"
           "17  Left-Hippocampus                        220 216 20  0\n"
           "53  Right-Hippocampus                       220 216 20  0\n";
    // A 24^3 1 mm "aseg": two boxes, 17 and 53.
    io::RawImage aseg;
    aseg.grid.dims = glm::ivec3(24);
    aseg.grid.worldFromVoxel = glm::dmat4(1.0);
    aseg.grid.worldFromVoxel[3] = glm::dvec4(-12.0, -12.0, -12.0, 1.0);
    aseg.type = io::ScalarType::UInt8;
    aseg.bytes.assign(aseg.grid.voxelCount(), 0);
    for (int k = 8; k < 16; ++k)
        for (int j = 8; j < 16; ++j)
            for (int i = 2; i < 22; ++i) aseg.bytes[aseg.grid.index(i, j, k)] = i < 12 ? 17 : 53;
    io::writeImage(aseg, dir / "aseg.mgz");
    const std::string withLut = "env FREESURFER_HOME='" + home.string() + "'";

    const CliRun info = runVolclip(dir, "info aseg.mgz", withLut);
    expectOk(info);
    EXPECT_NE(info.out.find("Left-Hippocampus"), std::string::npos) << info.out;
    EXPECT_NE(info.out.find("Right-Hippocampus"), std::string::npos) << info.out;
    expectOk(
        runVolclip(dir, "mesh --labels aseg.mgz --names Left-Hippocampus --output l.stl", withLut));
    EXPECT_TRUE(fs::exists(dir / "l.stl"));
    expectOk(runVolclip(dir,
                        "render --size 32x32 --labels aseg.mgz --clip-labels Left-Hippocampus "
                        "--output clip.png",
                        withLut));
    EXPECT_TRUE(fs::exists(dir / "clip.png"));
    // IDs and names mixed in one list: 53 by its ID, 17 by its name; the tags alike.
    expectOk(runVolclip(dir,
                        "render --size 32x32 --labels aseg.mgz --clip-labels 53,Left-Hippocampus "
                        "--tags on --tag-labels 53,Left-Hippocampus --save-preset mixed.json "
                        "--output mixed.png",
                        withLut));
    EXPECT_TRUE(fs::exists(dir / "mixed.png"));
    const std::string mixed = test::readText(dir / "mixed.json");
    EXPECT_NE(mixed.find("\"labels\": \"17,53\""), std::string::npos) << mixed;
    // Tags by name: the scene saved tags label 17 alone.
    expectOk(runVolclip(dir,
                        "render --size 32x32 --labels aseg.mgz --tags on --tag-labels "
                        "Left-Hippocampus --save-preset tagged.json --output tagged.png",
                        withLut));
    const std::string tagged = test::readText(dir / "tagged.json");
    const std::size_t tags = tagged.find("\"tags\"");
    ASSERT_NE(tags, std::string::npos) << tagged;
    EXPECT_NE(tagged.find("\"labels\": \"17\"", tags), std::string::npos) << tagged;
    // The same LUT given with --label-table, FREESURFER_HOME unset.
    expectOk(runVolclip(dir,
                        "mesh --labels aseg.mgz --label-table fs/FreeSurferColorLUT.txt --names "
                        "Right-Hippocampus --output r.stl",
                        "env -u FREESURFER_HOME"));
    // Without either: numeric ids only.
    const CliRun bare =
        runVolclip(dir, "mesh --labels aseg.mgz --names Left-Hippocampus --output none.stl",
                   "env -u FREESURFER_HOME");
    EXPECT_EQ(bare.exitCode, 2) << bare.err;
    EXPECT_NE(bare.err.find("no label table beside aseg.mgz"), std::string::npos) << bare.err;
    expectOk(runVolclip(dir, "mesh --labels aseg.mgz --ids 17 --output ids.stl",
                        "env -u FREESURFER_HOME"));
}

} // namespace
