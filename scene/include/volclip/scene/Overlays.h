#pragma once

#include "volclip/io/RawImage.h"
#include "volclip/render/Overlay.h"
#include "volclip/scene/SceneSpec.h"

#include <filesystem>
#include <memory>
#include <string>
#include <utility>

/// The files of overlays as SceneBuilder reads them: an overlay's values from an image, its
/// colour maps from a built-in name or a colour table file (docs/formats.md).
namespace volclip::scene {

/// The values of `raw` in its file's units (slope and intercept applied) as an overlay volume,
/// NaN kept (no value there), summarized. Throws Error naming `nameForErrors` for an infinite
/// value.
render::OverlayVolume overlayVolumeFromRaw(const io::RawImage& raw,
                                           const std::string& nameForErrors);

/// A colour table file: `.lut`, the binary table of MRIcron and ImageJ (256 red bytes, then 256
/// green, then 256 blue; 800 bytes with a 32-byte header are taken too) or MRIcron's text form
/// (256 lines "S index red green blue", each 0..255, after "*" comment lines), or `.csv`, lines of
/// `value,#rrggbb` (a header line first allowed) with at least two distinct values, the colours
/// spread over the map from the lowest value to the highest (render::colourMapFromPoints).
/// Throws Error naming the file and what is wrong.
render::ColourMap readColourTable(const std::filesystem::path& file);

/// The colour map `nameOrFile` names: a built-in one (render::ColourMapName's names), else a
/// colour table file (readColourTable). Throws SpecError naming `field` (a preset's key,
/// "overlays[0].colours") for a name that is neither, listing the built-in names, or for a bad
/// table.
render::ColourMap colourMapOf(const std::string& nameOrFile, const std::string& field);

/// The thresholds (low, high) an overlay spec asks for over values whose largest |value| is
/// `maxAbs`: its own, else half the largest |value| (at most its high) and the largest (at
/// least its low).
std::pair<float, float> overlayThresholds(const OverlaySpec& spec, float maxAbs);

/// The overlay the renderers take: the spec's look (colour maps, thresholds, opacity, style,
/// clipping) over `volume`. Throws SpecError naming `field` ("overlays[0]") for a colour map it
/// cannot make.
render::Overlay overlayOf(const OverlaySpec& spec,
                          const std::shared_ptr<const render::OverlayVolume>& volume,
                          const std::string& field);

} // namespace volclip::scene
