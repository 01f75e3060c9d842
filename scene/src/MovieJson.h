#pragma once

// A movie spec as presets hold it (the `movie` key) and as keyframe files hold keyframes.
// Private to the library.

#include "PresetReader.h"

#include "volclip/scene/SceneSpec.h"

#include <nlohmann/json.hpp>

#include <vector>

namespace volclip::scene::detail {

/// The `movie` object of a preset.
void readMovie(Reader r, MovieSpec& movie);
nlohmann::json movieJson(const MovieSpec& movie);

/// A list of keyframes (`keyframes`, each an object).
std::vector<KeyframeSpec> readKeyframeList(Reader& r, const char* key);

} // namespace volclip::scene::detail
