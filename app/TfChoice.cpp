#include "TfChoice.h"

#include "volclip/io/Error.h"

#include <algorithm>

namespace volclip::app {

render::TransferFunction TfChoice::resolve(const render::Window& sceneWindow,
                                           const std::string& what) const
{
    if (custom) return *custom;
    const std::vector<std::string> names = render::transferFunctionPresetNames();
    if (std::find(names.begin(), names.end(), preset) == names.end()) {
        std::string known;
        for (const std::string& name : names) known += (known.empty() ? "" : ", ") + name;
        throw Error(what + " " + preset + ": unknown transfer function (known: " + known + ")");
    }
    render::Window over = sceneWindow;
    if (window || level) {
        const double width = window.value_or(sceneWindow.high - sceneWindow.low);
        const double centre = level.value_or(0.5 * (sceneWindow.low + sceneWindow.high));
        over = render::Window::fromWidthLevel(width, centre);
    }
    return render::transferFunctionPreset(preset, over);
}

} // namespace volclip::app
