#include "ImageCompare.h"
#include "OverlayTestData.h"
#include "Pinhole.h"
#include "TestData.h"
#include "Tolerances.h"

#include "volclip/gl/Context.h"
#include "volclip/gl/GlObject.h"
#include "volclip/gl/Readback.h"
#include "volclip/io/LabelMap.h"
#include "volclip/io/Volume.h"
#include "volclip/reference/ReferenceRenderer.h"
#include "volclip/render/RayCaster.h"
#include "volclip/segmentation/Shape.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

namespace volclip::test {
namespace {

using render::ClipMode;
using render::Compositor;
using render::OverlayMode;

/// Colin27 with the z-map of OverlayTestData.h on its own grid (MNI 2 mm, x flipped), an
/// oblique camera, and a box that cuts the positive blob's corner of the head away.
class OverlayGLTest : public ::testing::Test {
protected:
    void SetUp() override
    {
        VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
        static const io::Volume colin = io::readVolume(ch2);
        volume_ = &colin;
        context_ = gl::createHeadlessContext();
        tf_ = render::transferFunctionPreset("mr-translucent", {colin.minValue, colin.maxValue});
        camera_ = render::OrbitCamera::framing(colin.grid);
        camera_.azimuthDeg = 120.0; // from the patient's right and behind
        camera_.elevationDeg = 30.0;
        settings_.size = {128, 128};
        overlay_.volume = std::make_shared<render::OverlayVolume>(zMapOverlayVolume());
        overlay_.low = 2.3f;
        overlay_.high = 6.0f;
        overlay_.opacity = 0.6f;
        const segmentation::Shape box = segmentation::Shape::parse("box:20,-70,25,100,40,120");
        clips_.mode = ClipMode::Cut;
        render::ClipObject object;
        object.technique = render::ClipTechnique::DepthPeel;
        object.mesh = std::make_shared<io::Mesh>(box.mesh());
        clips_.objects.push_back(object);
    }

    render::OverlaySet overlays(OverlayMode mode, bool clipped) const
    {
        render::Overlay overlay = overlay_;
        overlay.mode = mode;
        overlay.clipped = clipped;
        return {{overlay}};
    }
    io::Image gpu(const render::OverlaySet& overlays, const render::ClipSet& clips,
                  const render::TransferFunction& tf) const
    {
        render::RayCaster rayCaster(*volume_);
        rayCaster.setTransferFunction(tf);
        rayCaster.setClipSet(clips);
        rayCaster.setOverlays(overlays);
        return rayCaster.render(camera_, settings_);
    }
    io::Image reference(const render::OverlaySet& overlays, const render::ClipSet& clips,
                        const render::TransferFunction& tf) const
    {
        return reference::renderReference({.volume = *volume_,
                                           .tf = tf,
                                           .camera = camera_,
                                           .settings = settings_,
                                           .clips = clips,
                                           .overlays = overlays});
    }

    const io::Volume* volume_ = nullptr;
    std::unique_ptr<gl::Context> context_;
    render::TransferFunction tf_;
    render::OrbitCamera camera_;
    render::RenderSettings settings_;
    render::Overlay overlay_;
    render::ClipSet clips_;
};

/// Pixels where two pictures differ by more than 24 in some channel.
int changedPixels(const io::Image& a, const io::Image& b)
{
    int changed = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x)
            for (int c = 0; c < 3; ++c)
                if (std::abs(int(a.pixel(x, y)[c]) - int(b.pixel(x, y)[c])) > 24) {
                    ++changed;
                    break;
                }
    return changed;
}

/// The GPU's trilinear overlay samples and colour lookups against the reference's, which compute
/// the same in float (render/core Overlay.cpp): rounding alone (measured: max delta 0-1).
const ImageTolerance kOverlayRounding = kRoundingOnly;

} // namespace

TEST_F(OverlayGLTest, TheGpuDrawsWhatTheReferenceDrawsInBothStylesClippedAndUnclipped)
{
    const io::Image plain = gpu({}, clips_, tf_);
    for (const OverlayMode mode : {OverlayMode::Blend, OverlayMode::OnTop})
        for (const bool clipped : {true, false}) {
            const std::string label =
                std::string("overlay-") + nameOf(mode) + (clipped ? "-clipped" : "-unclipped");
            const render::OverlaySet set = overlays(mode, clipped);
            const io::Image actual = gpu(set, clips_, tf_);
            const io::Image expected = reference(set, clips_, tf_);
            VOLCLIP_EXPECT_IMAGES_CLOSE(label, actual, expected, kOverlayRounding);
            // The overlay shows: a picture other than the anatomy's alone (the negative blob
            // at least, which the box leaves: measured 34-63 pixels).
            EXPECT_GT(changedPixels(actual, plain), 20) << label;
        }
    // Left whole, the positive blob shows where the box cut the head away.
    const io::Image clipped = gpu(overlays(OverlayMode::Blend, true), clips_, tf_);
    const io::Image unclipped = gpu(overlays(OverlayMode::Blend, false), clips_, tf_);
    EXPECT_GT(changedPixels(clipped, unclipped), 15); // measured 26
}

/// Slices sample at other depths than the rays (planes through the volume's bounding sphere), so
/// the two differ by more than rounding; unlit, they stay close. Measured (4 pictures): object
/// PSNR 35.96-36.02 dB, max delta 13-21, no pixel off by more than 24.
TEST_F(OverlayGLTest, TheSlicingCompositorDrawsOverlaysAsTheRaysDo)
{
    settings_.compositor = Compositor::Slices;
    settings_.shading = false;
    for (const OverlayMode mode : {OverlayMode::Blend, OverlayMode::OnTop})
        for (const bool clipped : {true, false}) {
            const std::string label = std::string("overlay-slices-") + nameOf(mode) +
                                      (clipped ? "-clipped" : "-unclipped");
            const render::OverlaySet set = overlays(mode, clipped);
            const io::Image actual = gpu(set, clips_, tf_);
            settings_.compositor = Compositor::RayCast;
            const io::Image expected = reference(set, clips_, tf_);
            settings_.compositor = Compositor::Slices;
            const ImageDifference d = compareImages(actual, expected, 24);
            EXPECT_GE(d.psnrDb, 35.0) << label;
            EXPECT_LT(d.maxChannelDelta, 40) << label;
            EXPECT_LT(d.failingFraction, 0.01) << label;
            EXPECT_GT(d.maskPixels, 1000u) << label;
        }
}

TEST_F(OverlayGLTest, EachBlobShowsWhereThePinholeCameraPutsItsCentreInItsOwnColours)
{
    // The anatomy transparent: only the overlay shows, on black.
    render::TransferFunction clear = tf_;
    for (render::TfPoint& point : clear.points) point.opacity = 0.0;
    settings_.size = {192, 192};
    settings_.shading = false;
    settings_.background = glm::vec3(0.0f);
    camera_.azimuthDeg = 35.0;
    camera_.elevationDeg = 25.0;
    render::OverlaySet set = overlays(OverlayMode::Blend, true);
    set.overlays[0].opacity = 0.3f;
    const io::Image image = gpu(set, {}, clear);
    const Pinhole pinhole = Pinhole::of(camera_, settings_.size);
    for (const ZMapBlob& blob : {kPositiveBlob, kNegativeBlob}) {
        const bool positive = blob.peak > 0.0;
        // The blob's pixels: red-dominant for the positive (hot), blue or green for the negative
        // (blue-green); weighted by their brightness.
        glm::dvec2 sum(0.0);
        double weight = 0.0;
        for (int y = 0; y < image.height; ++y)
            for (int x = 0; x < image.width; ++x) {
                const std::uint8_t* p = image.pixel(x, y);
                const double red = p[0], other = std::max(p[1], p[2]);
                const bool ofBlob = positive ? red > other : other > red;
                if (!ofBlob) continue;
                const double w = positive ? red : other;
                sum += w * glm::dvec2(x + 0.5, y + 0.5);
                weight += w;
            }
        ASSERT_GT(weight, 0.0) << (positive ? "positive" : "negative") << " blob not drawn";
        const glm::dvec2 centroid = sum / weight;
        const glm::dvec2 expected = pinhole.project(blob.centreMm);
        EXPECT_LT(glm::length(centroid - expected), 0.5)
            << (positive ? "positive" : "negative") << " blob at " << centroid.x << ", "
            << centroid.y << "; its centre projects to " << expected.x << ", " << expected.y;
        // Its own map: at the centre the hot map's red, or blue-green's blue and green.
        const std::uint8_t* centre = image.pixel(int(expected.x), int(expected.y));
        if (positive)
            EXPECT_GT(int(centre[0]), int(centre[2]) + 40);
        else
            EXPECT_GT(int(centre[1]) + int(centre[2]), int(centre[0]) + 40);
    }
}

TEST_F(OverlayGLTest, EmptySpaceSkippingKeepsBlocksWhereOnlyTheOverlayShows)
{
    // A blob above the head, where Colin27 is black and the transfer function leaves every
    // block empty: skipped by the volume's occupancy alone, it would not show.
    auto above = std::make_shared<render::OverlayVolume>();
    above->grid = mni2mmGrid();
    above->values.assign(above->grid.voxelCount(), 0.0f);
    const glm::dvec3 centre(0.0, -20.0, 100.0);
    for (int z = 0; z < above->grid.dims.z; ++z)
        for (int y = 0; y < above->grid.dims.y; ++y)
            for (int x = 0; x < above->grid.dims.x; ++x) {
                const glm::dvec3 world(above->grid.worldFromVoxel * glm::dvec4(x, y, z, 1.0));
                if (glm::length(world - centre) < 8.0)
                    above->values[above->grid.index(x, y, z)] = 5.0f;
            }
    render::summarize(*above);
    render::OverlaySet set = overlays(OverlayMode::Blend, true);
    set.overlays[0].volume = above;
    const io::Image actual = gpu(set, {}, tf_);
    const io::Image expected = reference(set, {}, tf_);
    VOLCLIP_EXPECT_IMAGES_CLOSE("overlay-above-head", actual, expected, kOverlayRounding);
    EXPECT_GT(changedPixels(actual, gpu({}, {}, tf_)), 15); // measured 31
}

TEST_F(OverlayGLTest, ASecondModalityOnAFinerGridOfItsOwnIsSampledThere)
{
    // Colin27 inverted on a 1.5 mm grid: the dark of the anatomy (the ventricles, sulci) bright
    // in grey, sampled through the overlay's own grid, not resampled onto the volume's.
    const io::RawImage raw = invertedOnGrid(*volume_, 1.5);
    auto inverted = std::make_shared<render::OverlayVolume>();
    inverted->grid = raw.grid;
    inverted->values.resize(raw.grid.voxelCount());
    std::memcpy(inverted->values.data(), raw.bytes.data(), inverted->values.size() * sizeof(float));
    render::summarize(*inverted);
    ASSERT_NE(inverted->grid.dims, volume_->grid.dims);
    render::OverlaySet set = overlays(OverlayMode::Blend, true);
    render::Overlay& overlay = set.overlays[0];
    overlay.volume = inverted;
    overlay.positive = render::builtinColourMap(render::ColourMapName::Grey);
    overlay.low = 0.85f * inverted->maxAbs;
    overlay.high = inverted->maxAbs;
    overlay.opacity = 0.2f;
    const io::Image actual = gpu(set, clips_, tf_);
    VOLCLIP_EXPECT_IMAGES_CLOSE("overlay-second-modality", actual, reference(set, clips_, tf_),
                                kOverlayRounding);
    EXPECT_GT(changedPixels(actual, gpu({}, clips_, tf_)), 200);
}

TEST_F(OverlayGLTest, ProbesCutsTagsLeftWholeAndOpacityInAlphaAsTheReference)
{
    // The hippocampi tagged and left whole by the clip objects, beside overlays clipped or not:
    // the clipped-away stretches are marched for both; a probe's pixels outside the box are
    // drawn where something left whole may show; alpha holds the opacity (as Python's pictures).
    VOLCLIP_REQUIRE_MRICRON(aalFile, "aal.nii.gz");
    const io::LabelMap aal = io::readLabelMap(aalFile);
    ASSERT_EQ(aal.grid.dims, volume_->grid.dims);
    auto map = std::make_shared<io::LabelMap>(aal);
    for (std::uint16_t& label : map->labels) label = label == 37 || label == 38 ? 1 : 0;
    render::TagSet tags;
    tags.tags = map;
    tags.styles.resize(1);
    tags.styles[0].colour = {0.2f, 1.0f, 0.2f};
    tags.styles[0].clipped = false;
    settings_.size = {96, 96};
    settings_.opacityInAlpha = true;
    for (const ClipMode clipMode : {ClipMode::Probe, ClipMode::Cut})
        for (const OverlayMode mode : {OverlayMode::Blend, OverlayMode::OnTop})
            for (const bool clipped : {true, false}) {
                render::ClipSet clips = clips_;
                clips.mode = clipMode;
                const render::OverlaySet set = overlays(mode, clipped);
                const std::string label = std::string("overlay-tags-") + nameOf(clipMode) + "-" +
                                          nameOf(mode) + (clipped ? "-clipped" : "-unclipped");
                render::RayCaster rayCaster(*volume_);
                rayCaster.setTransferFunction(tf_);
                rayCaster.setClipSet(clips);
                rayCaster.setTagSet(tags);
                rayCaster.setOverlays(set);
                const io::Image actual = rayCaster.render(camera_, settings_);
                const io::Image expected = reference::renderReference({.volume = *volume_,
                                                                       .tf = tf_,
                                                                       .camera = camera_,
                                                                       .settings = settings_,
                                                                       .clips = clips,
                                                                       .tags = tags,
                                                                       .overlays = set});
                VOLCLIP_EXPECT_IMAGES_CLOSE(label, actual, expected, kOverlayRounding);
                int alphaDelta = 0;
                for (std::size_t i = 3; i < actual.rgba.size(); i += 4)
                    alphaDelta =
                        std::max(alphaDelta, std::abs(int(actual.rgba[i]) - int(expected.rgba[i])));
                EXPECT_LE(alphaDelta, 3) << label;
            }
}

TEST_F(OverlayGLTest, AFrameDrawnInBandsOfRowsIsTheFrameDrawnWhole)
{
    // The viewer draws in bands of rows; the overlays on top are drawn band by band over the
    // anatomy's rows, cut to the screen rectangle of their blocks and to the clip footprint.
    settings_.size = {96, 80};
    const glm::ivec2 size = settings_.size;
    for (const OverlayMode mode : {OverlayMode::Blend, OverlayMode::OnTop}) {
        SCOPED_TRACE(nameOf(mode));
        render::RayCaster rayCaster(*volume_);
        rayCaster.setTransferFunction(tf_);
        rayCaster.setClipSet(clips_);
        rayCaster.setOverlays(overlays(mode, false));
        const io::Image whole = rayCaster.render(camera_, settings_);
        const gl::Framebuffer framebuffer = gl::createFramebuffer();
        const gl::Renderbuffer colour = gl::createRenderbuffer();
        glNamedRenderbufferStorage(colour.id(), GL_RGBA8, size.x, size.y);
        glNamedFramebufferRenderbuffer(framebuffer.id(), GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                       colour.id());
        glBindFramebuffer(GL_FRAMEBUFFER, framebuffer.id());
        int bandsDrawn = 1;
        const render::DrawInBands bands{12, [&](int, int) {
                                            ++bandsDrawn;
                                            return 16;
                                        }};
        ASSERT_TRUE(rayCaster.draw(camera_, settings_, {0, 0, size.x, size.y}, bands));
        const io::Image banded = gl::readPixels(size);
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        EXPECT_GE(bandsDrawn, 5);
        EXPECT_TRUE(banded.rgba == whole.rgba);
        EXPECT_GT(changedPixels(whole, gpu({}, clips_, tf_)), 15);
    }
}

} // namespace volclip::test
