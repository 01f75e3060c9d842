// volclip-xinput: real mouse and key events for a window on an X display (XTest), so the
// viewer's tests go through its input handling as a user's hands would.
//
//   volclip-xinput wait-window TITLE SECONDS  move X Y  drag X0 Y0 X1 Y1 BUTTON STEPS
//                  click X Y BUTTON  double-click X Y BUTTON  key NAME  chord NAME+NAME...
//                  type TEXT PRESS_MS GAP_MS  wait-file PATH SECONDS  sleep MS ...
//
// type presses each character's key for PRESS_MS, then waits GAP_MS (letters and digits);
// wait-file waits until PATH exists (a viewer script's `layout` step writes it when it is
// reached).
//
// Coordinates are relative to the window found by wait-window (the first whose name starts
// with TITLE). Exit code 0 when every step ran, 1 otherwise (with the reason on stderr).

#include <X11/Xlib.h>
#include <X11/Xutil.h>
#include <X11/extensions/XTest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace {

/// The window's title in UTF-8 (GLFW sets it as UTF8_STRING, which XFetchName does not read).
std::string titleOf(Display* display, Window window)
{
    XTextProperty property;
    std::string title;
    if (XGetWMName(display, window, &property) && property.value) {
        char** list = nullptr;
        int count = 0;
        if (Xutf8TextPropertyToTextList(display, &property, &list, &count) >= Success && count > 0)
            title = list[0];
        if (list) XFreeStringList(list);
        XFree(property.value);
    }
    return title;
}

Window findWindow(Display* display, Window root, const std::string& title)
{
    XWindowAttributes attributes;
    if (titleOf(display, root).rfind(title, 0) == 0 &&
        XGetWindowAttributes(display, root, &attributes) && attributes.map_state == IsViewable)
        return root;
    Window parent = 0, rootReturn = 0;
    Window* children = nullptr;
    unsigned count = 0;
    if (!XQueryTree(display, root, &rootReturn, &parent, &children, &count)) return 0;
    Window found = 0;
    for (unsigned i = 0; i < count && !found; ++i) found = findWindow(display, children[i], title);
    if (children) XFree(children);
    return found;
}

void pause(int milliseconds)
{
    std::this_thread::sleep_for(std::chrono::milliseconds(milliseconds));
}

} // namespace

int main(int argc, char** argv)
{
    Display* display = XOpenDisplay(nullptr);
    if (!display) {
        std::fprintf(stderr, "volclip-xinput: cannot open the display\n");
        return 1;
    }
    int ignored = 0;
    if (!XTestQueryExtension(display, &ignored, &ignored, &ignored, &ignored)) {
        std::fprintf(stderr, "volclip-xinput: the display has no XTest\n");
        return 1;
    }
    const Window root = DefaultRootWindow(display);
    int originX = 0, originY = 0;
    const std::vector<std::string> args(argv + 1, argv + argc);
    const auto number = [&](std::size_t i) { return std::atoi(args.at(i).c_str()); };
    const auto moveTo = [&](int x, int y) {
        XTestFakeMotionEvent(display, -1, originX + x, originY + y, CurrentTime);
        XFlush(display);
        pause(30);
    };
    try {
        for (std::size_t i = 0; i < args.size();) {
            const std::string& verb = args[i];
            if (verb == "wait-window") {
                const std::string title = args.at(i + 1);
                const auto deadline =
                    std::chrono::steady_clock::now() + std::chrono::seconds(number(i + 2));
                Window window = 0;
                while (!(window = findWindow(display, root, title))) {
                    if (std::chrono::steady_clock::now() > deadline) {
                        std::fprintf(stderr, "volclip-xinput: no window named %s\n", title.c_str());
                        return 1;
                    }
                    pause(100);
                }
                Window child = 0;
                XTranslateCoordinates(display, window, root, 0, 0, &originX, &originY, &child);
                i += 3;
            } else if (verb == "move") {
                moveTo(number(i + 1), number(i + 2));
                i += 3;
            } else if (verb == "drag" || verb == "click") {
                const bool drag = verb == "drag";
                const int button = number(i + (drag ? 5 : 3));
                const int steps = drag ? std::max(number(i + 6), 1) : 0;
                const int x0 = number(i + 1), y0 = number(i + 2);
                const int x1 = drag ? number(i + 3) : x0, y1 = drag ? number(i + 4) : y0;
                moveTo(x0, y0);
                XTestFakeButtonEvent(display, unsigned(button), True, CurrentTime);
                XFlush(display);
                pause(300);
                // Slow enough for a loaded machine: each step and the release get frames of
                // their own (ImGui reads the cursor once a frame).
                for (int s = 1; s <= steps; ++s) {
                    moveTo(x0 + (x1 - x0) * s / steps, y0 + (y1 - y0) * s / steps);
                    pause(150);
                }
                pause(500);
                XTestFakeButtonEvent(display, unsigned(button), False, CurrentTime);
                XFlush(display);
                pause(60);
                i += drag ? 7 : 4;
            } else if (verb == "key") {
                const KeySym symbol = XStringToKeysym(args.at(i + 1).c_str());
                const KeyCode code = XKeysymToKeycode(display, symbol);
                if (symbol == NoSymbol || code == 0) {
                    std::fprintf(stderr, "volclip-xinput: unknown key %s\n", args[i + 1].c_str());
                    return 1;
                }
                XTestFakeKeyEvent(display, code, True, CurrentTime);
                XFlush(display);
                pause(60);
                XTestFakeKeyEvent(display, code, False, CurrentTime);
                XFlush(display);
                pause(60);
                i += 2;
            } else if (verb == "chord") {
                // MODIFIER+KEY (Control_L+z, Control_L+Shift_L+z): each key down in order, then
                // up in reverse.
                std::vector<KeyCode> codes;
                const std::string& chord = args.at(i + 1);
                for (std::size_t start = 0; start <= chord.size();) {
                    std::size_t end = chord.find('+', start);
                    if (end == std::string::npos) end = chord.size();
                    const std::string name = chord.substr(start, end - start);
                    const KeySym symbol = XStringToKeysym(name.c_str());
                    const KeyCode code = symbol == NoSymbol ? 0 : XKeysymToKeycode(display, symbol);
                    if (code == 0) {
                        std::fprintf(stderr, "volclip-xinput: unknown key %s\n", name.c_str());
                        return 1;
                    }
                    codes.push_back(code);
                    start = end + 1;
                }
                for (KeyCode code : codes) {
                    XTestFakeKeyEvent(display, code, True, CurrentTime);
                    XFlush(display);
                    pause(80);
                }
                for (auto code = codes.rbegin(); code != codes.rend(); ++code) {
                    XTestFakeKeyEvent(display, *code, False, CurrentTime);
                    XFlush(display);
                    pause(80);
                }
                i += 2;
            } else if (verb == "double-click") {
                const int button = number(i + 3);
                moveTo(number(i + 1), number(i + 2));
                for (int click = 0; click < 2; ++click) {
                    XTestFakeButtonEvent(display, unsigned(button), True, CurrentTime);
                    XFlush(display);
                    pause(40);
                    XTestFakeButtonEvent(display, unsigned(button), False, CurrentTime);
                    XFlush(display);
                    pause(60);
                }
                i += 4;
            } else if (verb == "type") {
                const std::string& text = args.at(i + 1);
                const int press = number(i + 2), gap = number(i + 3);
                for (const char c : text) {
                    const KeyCode code =
                        XKeysymToKeycode(display, XStringToKeysym(std::string(1, c).c_str()));
                    if (code == 0) {
                        std::fprintf(stderr, "volclip-xinput: cannot type '%c'\n", c);
                        return 1;
                    }
                    XTestFakeKeyEvent(display, code, True, CurrentTime);
                    XFlush(display);
                    pause(press);
                    XTestFakeKeyEvent(display, code, False, CurrentTime);
                    XFlush(display);
                    pause(gap);
                }
                i += 4;
            } else if (verb == "wait-file") {
                const std::string path = args.at(i + 1);
                const auto deadline =
                    std::chrono::steady_clock::now() + std::chrono::seconds(number(i + 2));
                while (!std::ifstream(path)) {
                    if (std::chrono::steady_clock::now() > deadline) {
                        std::fprintf(stderr, "volclip-xinput: %s did not appear\n", path.c_str());
                        return 1;
                    }
                    pause(50);
                }
                i += 3;
            } else if (verb == "sleep") {
                pause(number(i + 1));
                i += 2;
            } else {
                std::fprintf(stderr, "volclip-xinput: unknown step %s\n", verb.c_str());
                return 1;
            }
        }
    } catch (const std::out_of_range&) {
        std::fprintf(stderr, "volclip-xinput: a step lacks its values\n");
        return 1;
    }
    XCloseDisplay(display);
    return 0;
}
