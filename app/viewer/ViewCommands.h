#pragma once

#include "Commands.h"

namespace volclip::app {

/// `view`: the interactive viewer on a volume (needs a display).
CommandRunner addViewCommand(CLI::App& root);

/// `demo`: the viewer on the demo data, or without a display, demo pictures under out/.
CommandRunner addDemoCommand(CLI::App& root);

} // namespace volclip::app
