#include "ViewLayout.h"

#include "volclip/core/Error.h"
#include "volclip/scene/SceneSpec.h"

#include <algorithm>

namespace volclip::app {

const std::vector<std::string>& viewLayoutNames()
{
    return scene::viewerLayoutNames();
}

const std::vector<std::string>& viewNames()
{
    return scene::viewerViewNames();
}

namespace {

template <class Enum>
Enum parseName(const std::string& name, const std::vector<std::string>& names, const char* what)
{
    const auto found = std::find(names.begin(), names.end(), name);
    if (found != names.end()) return Enum(found - names.begin());
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    throw Error(std::string(what) + " " + name + ": expected one of " + list);
}

} // namespace

ViewLayout parseViewLayout(const std::string& name)
{
    return parseName<ViewLayout>(name, viewLayoutNames(), "layout");
}

ViewId parseViewName(const std::string& name)
{
    return parseName<ViewId>(name, viewNames(), "view");
}

std::array<ViewRect, 4> layoutViews(ViewLayout layout, ViewId focus, ViewRect area)
{
    std::array<ViewRect, 4> views{};
    const glm::vec2 o = area.origin;
    const glm::vec2 s = glm::max(area.size, glm::vec2(0.0f));
    switch (layout) {
    case ViewLayout::Large: {
        const float column = std::min(s.y / 3.0f, std::max(120.0f, s.x * 0.3f));
        const float cell = std::min(column, s.x);
        views[std::size_t(focus)] = {o, {std::max(s.x - cell, 0.0f), s.y}};
        float y = o.y;
        for (std::size_t v = 0; v < views.size(); ++v) {
            if (v == std::size_t(focus)) continue;
            views[v] = {{o.x + s.x - cell, y}, {cell, std::min(cell, o.y + s.y - y)}};
            y += cell;
        }
        break;
    }
    case ViewLayout::Grid: {
        const glm::vec2 half = glm::floor(s * 0.5f);
        for (std::size_t v = 0; v < views.size(); ++v) {
            const glm::vec2 cell(float(v % 2), float(v / 2));
            views[v] = {o + cell * half,
                        {v % 2 ? s.x - half.x : half.x, v / 2 ? s.y - half.y : half.y}};
        }
        break;
    }
    case ViewLayout::Row: {
        const float third = std::floor(s.x / 3.0f);
        const float row = std::min(third, std::floor(s.y * 0.4f));
        views[0] = {o, {s.x, s.y - row}};
        for (std::size_t v = 1; v < views.size(); ++v)
            views[v] = {{o.x + float(v - 1) * third, o.y + s.y - row},
                        {v == 3 ? s.x - 2.0f * third : third, row}};
        break;
    }
    case ViewLayout::Single: views[std::size_t(focus)] = {o, s}; break;
    }
    return views;
}

} // namespace volclip::app
