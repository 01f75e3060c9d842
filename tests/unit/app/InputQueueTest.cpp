// The viewer's input queue in front of Dear ImGui, with a real ImGui context and no window or
// GL: a key pressed and released between two frames reaches ImGui in two frames, a held key
// repeats, characters keep their order, two clicks in one frame are two clicks.

#include "InputQueue.h"
#include "ViewRenderer.h"

#include <GLFW/glfw3.h>
#include <imgui.h>

#include <gtest/gtest.h>

#include <string>

using volclip::app::InputEvent;
using volclip::app::InputQueue;

namespace {

/// An ImGui context that runs frames without a renderer (the font atlas built, never drawn).
class ImGuiFrames {
public:
    ImGuiFrames()
    {
        context_ = ImGui::CreateContext();
        ImGuiIO& io = ImGui::GetIO();
        io.IniFilename = nullptr;
        io.DisplaySize = ImVec2(400, 300);
        io.DeltaTime = 1.0f / 30.0f;
        io.KeyMap[ImGuiKey_Backspace] = GLFW_KEY_BACKSPACE;
        io.KeyMap[ImGuiKey_Enter] = GLFW_KEY_ENTER;
        unsigned char* pixels = nullptr;
        int width = 0, height = 0;
        io.Fonts->GetTexDataAsRGBA32(&pixels, &width, &height);
    }
    ~ImGuiFrames() { ImGui::DestroyContext(context_); }
    ImGuiFrames(const ImGuiFrames&) = delete;
    ImGuiFrames& operator=(const ImGuiFrames&) = delete;

    /// One frame: the queue's share of input, then `body` inside a window.
    template <class Body>
    void frame(InputQueue& queue, Body&& body)
    {
        queue.feed(ImGui::GetIO());
        ImGui::NewFrame();
        ImGui::SetNextWindowPos(ImVec2(0, 0));
        ImGui::SetNextWindowSize(ImVec2(400, 300));
        ImGui::Begin("test");
        body();
        ImGui::End();
        ImGui::Render();
    }

private:
    ImGuiContext* context_ = nullptr;
};

InputEvent key(int code, bool down)
{
    InputEvent event;
    event.type = InputEvent::Type::Key;
    event.code = code;
    event.down = down;
    return event;
}

InputEvent character(unsigned c)
{
    InputEvent event;
    event.type = InputEvent::Type::Character;
    event.character = c;
    return event;
}

InputEvent button(int code, bool down)
{
    InputEvent event;
    event.type = InputEvent::Type::MouseButton;
    event.code = code;
    event.down = down;
    return event;
}

InputEvent move(double x, double y)
{
    InputEvent event;
    event.type = InputEvent::Type::MouseMove;
    event.x = x;
    event.y = y;
    return event;
}

} // namespace

TEST(InputQueueTest, APressAndReleaseInOneFrameReachImGuiInTwoFrames)
{
    ImGuiFrames imgui;
    InputQueue queue;
    queue.push(key(GLFW_KEY_Q, true));
    queue.push(key(GLFW_KEY_Q, false));
    bool pressed = false, down = false;
    imgui.frame(queue, [&] {
        pressed = ImGui::IsKeyPressed(GLFW_KEY_Q);
        down = ImGui::IsKeyDown(GLFW_KEY_Q);
    });
    EXPECT_TRUE(pressed);
    EXPECT_TRUE(down);
    EXPECT_EQ(queue.size(), 1u); // the release waits
    bool released = false;
    imgui.frame(queue, [&] {
        released = ImGui::IsKeyReleased(GLFW_KEY_Q);
        down = ImGui::IsKeyDown(GLFW_KEY_Q);
    });
    EXPECT_TRUE(released);
    EXPECT_FALSE(down);
    EXPECT_TRUE(queue.empty());
}

TEST(InputQueueTest, AHeldKeyRepeats)
{
    ImGuiFrames imgui;
    InputQueue queue;
    queue.push(key(GLFW_KEY_BACKSPACE, true));
    int presses = 0;
    // One second of frames at 30 fps with the key held: the first press, then ImGui's repeat
    // (after io.KeyRepeatDelay, every io.KeyRepeatRate).
    for (int i = 0; i < 30; ++i)
        imgui.frame(queue, [&] { presses += ImGui::IsKeyPressed(GLFW_KEY_BACKSPACE) ? 1 : 0; });
    EXPECT_GT(presses, 5);
    queue.push(key(GLFW_KEY_BACKSPACE, false));
    int after = 0;
    for (int i = 0; i < 10; ++i)
        imgui.frame(queue, [&] { after += ImGui::IsKeyPressed(GLFW_KEY_BACKSPACE) ? 1 : 0; });
    EXPECT_EQ(after, 0);
}

TEST(InputQueueTest, CharactersTypedBetweenFramesKeepTheirOrderInATextField)
{
    ImGuiFrames imgui;
    InputQueue queue;
    char text[64] = "";
    bool focus = true, active = false;
    const auto field = [&] {
        if (focus) ImGui::SetKeyboardFocusHere();
        focus = false;
        ImGui::InputText("path", text, sizeof text);
        active = ImGui::IsItemActive();
    };
    // The field takes the keyboard within a few frames.
    for (int i = 0; i < 5 && !active; ++i) imgui.frame(queue, field);
    ASSERT_TRUE(active);
    const std::string typed = "/usr/share/mricron";
    // Each character a press, the character and a release, all before the next frame.
    for (const char c : typed) {
        const int code = c >= 'a' && c <= 'z' ? GLFW_KEY_A + (c - 'a') : GLFW_KEY_SLASH;
        queue.push(key(code, true));
        queue.push(character(static_cast<unsigned char>(c)));
        queue.push(key(code, false));
    }
    for (int i = 0; i < 100 && !queue.empty(); ++i) imgui.frame(queue, field);
    imgui.frame(queue, field);
    EXPECT_EQ(std::string(text), typed);
}

TEST(InputQueueTest, ACharacterTypedRightAfterABackspaceComesAfterIt)
{
    ImGuiFrames imgui;
    InputQueue queue;
    char text[64] = "";
    bool focus = true, active = false;
    const auto field = [&] {
        if (focus) ImGui::SetKeyboardFocusHere();
        focus = false;
        ImGui::InputText("path", text, sizeof text);
        active = ImGui::IsItemActive();
    };
    for (int i = 0; i < 5 && !active; ++i) imgui.frame(queue, field);
    ASSERT_TRUE(active);
    for (const char c : {'x', 'y'}) {
        queue.push(key(GLFW_KEY_A + (c - 'a'), true));
        queue.push(character(static_cast<unsigned char>(c)));
        queue.push(key(GLFW_KEY_A + (c - 'a'), false));
    }
    for (int i = 0; i < 10 && !queue.empty(); ++i) imgui.frame(queue, field);
    ASSERT_EQ(std::string(text), "xy");
    // Rollover typing, all between two frames: Backspace pressed, d pressed and typed before
    // Backspace is released. ImGui 1.86's field handles a frame's characters before its keys:
    // given all of it in one frame it would type d, then take it away again.
    queue.push(key(GLFW_KEY_BACKSPACE, true));
    queue.push(key(GLFW_KEY_D, true));
    queue.push(character('d'));
    queue.push(key(GLFW_KEY_BACKSPACE, false));
    queue.push(key(GLFW_KEY_D, false));
    for (int i = 0; i < 10 && !queue.empty(); ++i) imgui.frame(queue, field);
    imgui.frame(queue, field);
    EXPECT_EQ(std::string(text), "xd");
}

TEST(InputQueueTest, TwoClicksInOneFrameAreADoubleClick)
{
    ImGuiFrames imgui;
    InputQueue queue;
    queue.push(move(50, 60));
    imgui.frame(queue, [] {});
    for (int i = 0; i < 2; ++i) {
        queue.push(button(0, true));
        queue.push(button(0, false));
    }
    int clicks = 0;
    bool doubleClicked = false;
    for (int i = 0; i < 6; ++i)
        imgui.frame(queue, [&] {
            clicks += ImGui::IsMouseClicked(ImGuiMouseButton_Left) ? 1 : 0;
            doubleClicked = doubleClicked || ImGui::IsMouseDoubleClicked(ImGuiMouseButton_Left);
        });
    EXPECT_EQ(clicks, 2);
    EXPECT_TRUE(doubleClicked);
    EXPECT_EQ(ImGui::GetIO().MousePos.x, 50.0f);
}

TEST(InputQueueTest, AButtonIsPressedWhereTheCursorWasAndTheDragFollows)
{
    ImGuiFrames imgui;
    InputQueue queue;
    queue.push(move(10, 10));
    queue.push(button(0, true));
    queue.push(move(30, 10)); // the drag: after the press
    ImVec2 pressedAt;
    imgui.frame(queue, [&] { pressedAt = ImGui::GetIO().MousePos; });
    EXPECT_EQ(pressedAt.x, 10.0f);
    EXPECT_TRUE(ImGui::GetIO().MouseDown[0]);
    float dragged = 0.0f;
    imgui.frame(queue, [&] { dragged = ImGui::GetIO().MouseDelta.x; });
    EXPECT_EQ(dragged, 20.0f);
}

TEST(DragRenderSizeTest, AtMostAQuarterOfThePixelsAndFewerWhenFramesCostMore)
{
    using volclip::app::dragRenderSize;
    const glm::ivec2 view(512, 512);
    // Unmeasured: half the width and half the height.
    EXPECT_EQ(dragRenderSize(view, 0.0), glm::ivec2(256, 256));
    // Cheap frames are not made larger than a quarter of the pixels, odd sizes neither.
    EXPECT_EQ(dragRenderSize(view, 1e-6), glm::ivec2(256, 256));
    const glm::ivec2 odd = dragRenderSize({511, 513}, 1e-6);
    EXPECT_LE(4 * odd.x * odd.y, 511 * 513);
    // A frame of 512^2 at 1e-3 ms a pixel costs 262 ms: a 60 ms drag frame has
    // sqrt(60 / 262) = 0.478 of the width and height.
    const glm::ivec2 measured = dragRenderSize(view, 1e-3);
    EXPECT_EQ(measured, glm::ivec2(244, 244));
    EXPECT_NEAR(1e-3 * measured.x * measured.y, 60.0, 0.5);
    // Very slow frames: an eighth of the width and height at the least.
    EXPECT_EQ(dragRenderSize(view, 1.0), glm::ivec2(64, 64));
    // Tiny views keep 16 pixels a side.
    EXPECT_EQ(dragRenderSize({20, 20}, 1.0), glm::ivec2(16, 16));
}
