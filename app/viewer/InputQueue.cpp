#include "InputQueue.h"

#include <GLFW/glfw3.h>
#include <imgui.h>

#include <set>

namespace volclip::app {

namespace {

bool validKey(int key)
{
    return key >= 0 && key < 512;
}

bool validButton(int button)
{
    return button >= 0 && button < 5;
}

} // namespace

void InputQueue::feed(ImGuiIO& io)
{
    // What newer ImGui versions do with their own queue: after a transition of a key or a
    // button, a second one of the same waits; a key after text waits, and while a text field
    // has the keyboard text after a key does too (a field handles a frame's characters before
    // its keys, so Backspace after a character would take the one before it).
    const bool textField = io.WantTextInput;
    std::set<int> keysChanged, buttonsChanged;
    bool text = false;
    while (!events_.empty()) {
        const InputEvent& event = events_.front();
        if (event.type == InputEvent::Type::Key && validKey(event.code) &&
            keysDown_[event.code] != event.down) {
            if (keysChanged.count(event.code) || text || !buttonsChanged.empty()) break;
            keysChanged.insert(event.code);
            keysDown_[event.code] = event.down;
        } else if (event.type == InputEvent::Type::MouseButton && validButton(event.code) &&
                   buttonsDown_[event.code] != event.down) {
            if (buttonsChanged.count(event.code)) break;
            buttonsChanged.insert(event.code);
            buttonsDown_[event.code] = event.down;
        } else if (event.type == InputEvent::Type::Character) {
            if ((textField && !keysChanged.empty()) || !buttonsChanged.empty()) break;
            io.AddInputCharacter(event.character);
            text = true;
        } else if (event.type == InputEvent::Type::MouseMove) {
            // A move after a button's transition this frame waits too: the button is seen where
            // it was pressed, and the drag starts the frame after.
            if (!buttonsChanged.empty()) break;
            mouseX_ = event.x;
            mouseY_ = event.y;
            mouseKnown_ = true;
        } else if (event.type == InputEvent::Type::Scroll) {
            io.MouseWheelH += float(event.x);
            io.MouseWheel += float(event.y);
        } else if (event.type == InputEvent::Type::Focus) {
            // A press just before the focus went is seen first.
            if (!event.down && (!keysChanged.empty() || !buttonsChanged.empty())) break;
            io.AddFocusEvent(event.down);
            if (!event.down) {
                // Keys held when the window lost the focus would never be seen released.
                for (bool& key : keysDown_) key = false;
                for (bool& button : buttonsDown_) button = false;
            }
        }
        events_.pop_front();
    }
    for (int key = 0; key < 512; ++key) io.KeysDown[key] = keysDown_[key];
    for (int button = 0; button < 5; ++button) io.MouseDown[button] = buttonsDown_[button];
    if (mouseKnown_) io.MousePos = ImVec2(float(mouseX_), float(mouseY_));
    io.KeyCtrl = keysDown_[GLFW_KEY_LEFT_CONTROL] || keysDown_[GLFW_KEY_RIGHT_CONTROL];
    io.KeyShift = keysDown_[GLFW_KEY_LEFT_SHIFT] || keysDown_[GLFW_KEY_RIGHT_SHIFT];
    io.KeyAlt = keysDown_[GLFW_KEY_LEFT_ALT] || keysDown_[GLFW_KEY_RIGHT_ALT];
    io.KeySuper = keysDown_[GLFW_KEY_LEFT_SUPER] || keysDown_[GLFW_KEY_RIGHT_SUPER];
}

} // namespace volclip::app
