#pragma once

// How the side panel's widgets act on the session: a refused action or value is shown, never
// fatal (ViewerPanels.cpp, MoviePanel.cpp).

#include "ViewerPanels.h"

#include "volclip/core/Error.h"
#include "volclip/core/Message.h"

#include <imgui.h>

#include <exception>

namespace volclip::app {

/// Run a panel action; a refused one (bad value, unwritable file) is shown, not fatal.
template <class Action>
inline void attempt(PanelState& panel, Action&& action)
{
    try {
        action();
        panel.message.clear();
    } catch (const std::exception& e) { // volclip::Error, and filesystem or JSON errors
        panel.message = e.what();
        warn(e.what());
    }
}

/// Run the action of field `id`; a refused value is shown next to that field (fieldNote), and
/// the field shows the value the session kept.
template <class Action>
inline void attemptField(PanelState& panel, const char* id, Action&& action)
{
    try {
        action();
        if (panel.fieldId == id) panel.fieldId.clear();
    } catch (const Error& e) {
        panel.fieldId = id;
        panel.fieldMessage = e.what();
    }
}

/// Why field `id` refused its last value, under it.
inline void fieldNote(const PanelState& panel, const char* id)
{
    if (panel.fieldId == id)
        ImGui::TextColored(ImVec4(1.0f, 0.5f, 0.4f, 1.0f), "%s",
                           oneLine(panel.fieldMessage).c_str());
}

} // namespace volclip::app
