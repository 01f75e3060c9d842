#pragma once

// What the bindings of volclip.Clip, Tags, Fade and Scene share: the Python-side objects of clip
// objects, tags and fading, and the checks of their arguments.

#include "Bindings.h"

#include "volclip/render/ClipObject.h"
#include "volclip/render/TransferFunction.h"
#include "volclip/scene/SceneSpec.h"
#include "volclip/scene/Text.h"
#include "volclip/segmentation/Shape.h"

#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace volclip::python {

/// An enum from its name, Error naming `what` (and the names) otherwise.
template <class Enum>
Enum named(const std::string& text, const std::string& what)
{
    return scene::parseNamed<Enum>(text, what);
}

/// "x,y,z", as the parsers read a vector back.
inline std::string vectorText(const glm::dvec3& v)
{
    return scene::formatNumbers({v.x, v.y, v.z});
}

/// volclip.Clip: one clip object or plane as Python made it, resolved when a Scene is made;
/// a Scene reads its transform and mode at each render.
struct PyClip {
    enum class Kind { Labels, Mesh, Shape, Plane };
    Kind kind = Kind::Shape;
    LabelChoice labels;
    fs::path meshPath;
    std::shared_ptr<const io::Mesh> mesh; ///< given as arrays
    segmentation::Shape shape;
    render::ClipPlane plane;
    render::ClipTechnique technique = render::ClipTechnique::DepthPeel;
    render::ClipMode mode = render::ClipMode::Cut;
    glm::dvec3 translate{0.0};
    glm::dvec3 rotate{0.0};
    double scale = 1.0;

    bool moved() const
    {
        return translate != glm::dvec3(0.0) || rotate != glm::dvec3(0.0) || scale != 1.0;
    }
    /// "labels 37,38", "sphere ...", "plane ... normal ...": for __repr__.
    std::string describe() const;
};

/// volclip.Tags: volume tagging as Python gave it, resolved against the label map of a Scene.
struct PyTags {
    LabelChoice labels;
    scene::Untagged untagged = scene::Untagged::Shown;
    scene::TagBoundaries boundaries = scene::TagBoundaries::Smooth;
    LabelChoice unclipped;
    float opacity = 1.0f;
    std::vector<std::pair<LabelChoice, render::TfPreset>> tfs;
    std::vector<std::pair<LabelChoice, glm::vec3>> colours;
    std::vector<std::pair<LabelChoice, float>> opacities;
    LabelChoice hidden;
};

/// volclip.Fade: focus + context fading as Python gave it.
struct PyFade {
    LabelChoice labels;
    float width = 15.0f;
    float context = 0.15f;
    int resolution = 128;
};

/// volclip.Overlay: an overlay as Python gave it, its values in memory or its file named, with
/// how it looks; a Scene copies its spec when it is made.
struct PyOverlay {
    scene::OverlaySpec spec;
    /// Where the values come from, for __repr__: "FILE", "Volume FILE", "nibabel image FILE",
    /// "array".
    std::string source;
    /// The threshold as given: none, LO, or (LO, HI).
    enum class Threshold { None, Low, LowHigh } threshold = Threshold::None;
    /// The frame shown of a 4D source (also when its values are in memory, where the spec
    /// names none).
    std::optional<int> frame;
};

} // namespace volclip::python
