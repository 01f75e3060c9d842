#include "volclip/scene/StandardViews.h"

#include "volclip/core/Error.h"

#include <algorithm>

namespace volclip::scene {

const std::vector<std::string>& standardViewNames()
{
    static const std::vector<std::string> names{"anterior", "posterior", "left",
                                                "right",    "superior",  "inferior"};
    return names;
}

StandardView parseStandardView(const std::string& name)
{
    const auto& names = standardViewNames();
    const auto found = std::find(names.begin(), names.end(), name);
    if (found == names.end())
        throw Error("view " + name +
                    ": expected anterior, posterior, left, right, superior or "
                    "inferior");
    return StandardView(found - names.begin());
}

void applyStandardView(CameraSpec& camera, StandardView view)
{
    // Azimuth 0 looks from anterior; +90 from the patient's left (render::OrbitCamera).
    static constexpr double kAzimuth[] = {0.0, 180.0, 90.0, -90.0, 180.0, 0.0};
    static constexpr double kElevation[] = {0.0, 0.0, 0.0, 0.0, 90.0, -90.0};
    camera.azimuthDeg = kAzimuth[int(view)];
    camera.elevationDeg = kElevation[int(view)];
}

} // namespace volclip::scene
