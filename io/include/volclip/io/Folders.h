#pragma once

#include <filesystem>
#include <vector>

namespace volclip::io {

/// Where a bare file name (a preset's volume or label map) is looked up after the folder that
/// names it: the folders of $VOLCLIP_DATA (colon-separated), then mricron-data's templates.
std::vector<std::filesystem::path> dataFolders();

/// The folders, of those that exist, where shipped presets are found by name: $VOLCLIP_PRESETS,
/// the install's share/volclip/presets beside the running program, and the source tree's
/// presets/.
std::vector<std::filesystem::path> presetFolders();

} // namespace volclip::io
