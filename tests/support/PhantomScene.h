#pragma once

#include "volclip/gl/Context.h"
#include "volclip/io/Phantom.h"
#include "volclip/reference/ReferenceRenderer.h"
#include "volclip/render/RayCaster.h"

#include <gtest/gtest.h>

#include <memory>

namespace volclip::test {

/// A GL test on the 64^3 phantom: a headless context, `mr-default` over the phantom's range,
/// a camera at azimuth 35 and elevation 25, 128 x 128; GPU and reference renders of clip and
/// tag sets with those settings (and the fade field `fade_`).
class PhantomSceneTest : public ::testing::Test {
protected:
    void SetUp() override
    {
        context_ = gl::createHeadlessContext();
        tf_ = render::transferFunctionPreset("mr-default", {volume_.minValue, volume_.maxValue});
        camera_ = render::OrbitCamera::framing(volume_.grid);
        camera_.azimuthDeg = 35.0;
        camera_.elevationDeg = 25.0;
        settings_.size = {128, 128};
    }

    /// The GPU ray caster's picture of `volume` (default: the phantom's).
    io::Image gpuOf(const io::Volume& volume, const render::ClipSet& clips,
                    const render::TagSet& tags = {})
    {
        render::RayCaster rayCaster(volume);
        rayCaster.setTransferFunction(tf_);
        rayCaster.setClipSet(clips);
        rayCaster.setTagSet(tags);
        rayCaster.setFade(fade_);
        return rayCaster.render(camera_, settings_);
    }
    io::Image gpu(const render::ClipSet& clips, const render::TagSet& tags = {})
    {
        return gpuOf(volume_, clips, tags);
    }
    io::Image
    reference(const render::ClipSet& clips, const render::TagSet& tags = {},
              reference::ReferenceClipping how = reference::ReferenceClipping::AsTechniques)
    {
        return reference::renderReference(
            {volume_, tf_, camera_, settings_, clips, tags, fade_, how});
    }

    const io::Phantom phantom_ = io::makePhantom(64);
    const io::Volume& volume_ = phantom_.volume;
    std::unique_ptr<gl::Context> context_;
    render::TransferFunction tf_;
    render::OrbitCamera camera_;
    render::RenderSettings settings_;
    render::FadeField fade_; ///< smooth fading of every render; none unless a test sets it
};

} // namespace volclip::test
