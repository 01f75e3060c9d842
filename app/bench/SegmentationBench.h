#pragma once

#include <string>

namespace volclip::app {

/// `volclip bench --segmentation`: times label map -> mesh, mesh -> signed distance field and
/// label map -> signed distance field on AAL (mricron-data; the phantom when missing), prints
/// a table and, when `jsonPath` is given, writes it as JSON.
int runSegmentationBench(const std::string& jsonPath);

} // namespace volclip::app
