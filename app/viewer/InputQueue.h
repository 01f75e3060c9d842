#pragma once

// The viewer's input in front of Dear ImGui. Debian's ImGui (1.86) has no input queue: it reads
// the state of each key and button once a frame, so a key pressed and released between two
// frames is never seen, and two clicks in one frame are one. GLFW's callbacks append events here
// instead, and each interface frame hands ImGui at most one down or up transition per key and
// per mouse button, as newer ImGui versions do ("trickling"): a press and its release reach ImGui
// in two frames, and the events after a second transition wait for the next frame, in order.

#include <deque>

struct ImGuiIO;

namespace volclip::app {

/// One input event, as GLFW reports it. Keys are GLFW key codes (which the ImGui GLFW backend
/// uses as indices of io.KeysDown), buttons GLFW's mouse buttons (0 left, 1 right, 2 middle).
struct InputEvent {
    enum class Type { Key, Character, MouseButton, MouseMove, Scroll, Focus };
    Type type = Type::Key;
    int code = 0;            ///< key or button
    bool down = false;       ///< key or button pressed; of Focus: gained
    unsigned character = 0;  ///< of Character: the Unicode code point
    double x = 0.0, y = 0.0; ///< of MouseMove: the position (-FLT_MAX: left the window); of
                             ///< Scroll: the offsets
};

class InputQueue {
public:
    void push(const InputEvent& event) { events_.push_back(event); }
    /// Give `io` this frame's share of the events: in order, until one would be a key's or a
    /// button's second transition this frame; those left wait for the next call. Call after the
    /// platform backend's NewFrame (which sets the buttons and cursor from GLFW's current state:
    /// this overrides them) and before ImGui::NewFrame().
    void feed(ImGuiIO& io);
    bool empty() const { return events_.empty(); }
    std::size_t size() const { return events_.size(); }

private:
    std::deque<InputEvent> events_;
    // The state ImGui was last given (it keeps no queue of its own to read back from).
    bool keysDown_[512] = {};
    bool buttonsDown_[5] = {};
    double mouseX_ = -3.4e38, mouseY_ = -3.4e38; // ImGui's "no mouse" position
    bool mouseKnown_ = false;
};

} // namespace volclip::app
