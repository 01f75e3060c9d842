#pragma once

#include "ImageCompare.h"

namespace volclip::test {

/// The GPU ray caster against the CPU reference where both follow the same rules (sampling,
/// classification, compositing, clip lookups): they differ by float rounding alone. Measured
/// over the GL tests that use it: max delta 0-1, no pixel off by more than 8, object PSNR from
/// 63 dB to identical. The bound that guards is the max delta: a shifted clip object, a dropped
/// tag or a flipped picture moves many pixels by far more than 3.
inline const ImageTolerance kRoundingOnly{
    .maxChannelDelta = 3, .maxFailingFraction = 0.0, .minPsnrDb = 60.0};

/// One renderer drawing one scene that reached it two ways (the viewer's session and
/// `volclip render` of the options or preset it saves): measured identical. One level of slack
/// for clip transforms that go through text (a preset's decimals) on the way.
inline const ImageTolerance kSameScene{
    .maxChannelDelta = 1, .maxFailingFraction = 0.0, .minPsnrDb = 70.0};

} // namespace volclip::test
