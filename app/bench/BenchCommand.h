#pragma once

#include "Commands.h"

namespace volclip::app {

/// `bench`: frames per second of volclip and of VTK's GPU ray caster, side by side, and the
/// segmentation, DICOM-scan and viewer benchmarks.
CommandRunner addBenchCommand(CLI::App& root);

} // namespace volclip::app
