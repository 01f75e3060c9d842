#pragma once

#include <glm/glm.hpp>

#include <array>
#include <string>
#include <vector>

namespace volclip::app {

/// How the viewer lays its four views (the 3D view and the axial, coronal and sagittal slices)
/// out in the area beside the panel (CPU only: no ImGui).
enum class ViewLayout {
    Large,  ///< "large": the focus view big, the other three in a column on its right
    Grid,   ///< "2x2": 3D and axial above, coronal and sagittal below
    Row,    ///< "1x3": the 3D view above, the three slices in a row below it
    Single, ///< "single": the focus view alone
};

/// The views, in the order layoutViews returns them.
enum class ViewId { ThreeD, Axial, Coronal, Sagittal };

/// "large", "2x2", "1x3", "single" in ViewLayout's order.
const std::vector<std::string>& viewLayoutNames();
/// "3d", "axial", "coronal", "sagittal" in ViewId's order.
const std::vector<std::string>& viewNames();
/// Throw Error naming what is allowed for a name that is none.
ViewLayout parseViewLayout(const std::string& name);
ViewId parseViewName(const std::string& name);

/// A rectangle of the window, pixels (origin at the top left); a view of size 0 is not shown.
struct ViewRect {
    glm::vec2 origin{0.0f};
    glm::vec2 size{0.0f};
    bool shown() const { return size.x >= 1.0f && size.y >= 1.0f; }
};

/// Where each view lies in `area` under `layout`, `focus` being the large (or single) view: in
/// ViewId order. The rectangles do not overlap and lie inside the area; Large's column is as
/// wide as a third of the area's height, at least 120 pixels and at most 30 % of its width
/// beyond that.
std::array<ViewRect, 4> layoutViews(ViewLayout layout, ViewId focus, ViewRect area);

} // namespace volclip::app
