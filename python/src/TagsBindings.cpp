// volclip.Tags and volclip.Fade: the label-based looks a Scene is given (paper section 7).

#include "SceneParts.h"

namespace volclip::python {

namespace {

/// The entries of a dict {ids or name: value} in order.
template <class Value, class Convert>
std::vector<std::pair<LabelChoice, Value>> labelDict(const py::object& object,
                                                     const std::string& what, Convert convert)
{
    std::vector<std::pair<LabelChoice, Value>> out;
    if (object.is_none()) return out;
    if (!py::isinstance<py::dict>(object))
        throw py::type_error(what + ": expected a dict {label id, name or tuple of them: value}");
    for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(object)) {
        LabelChoice labels = labelChoiceFrom(key, what, false);
        const std::string keyText = std::string(py::repr(key));
        out.emplace_back(std::move(labels), convert(value, what + "[" + keyText + "]"));
    }
    return out;
}

} // namespace

void addTags(py::module_& m)
{
    py::class_<PyTags, std::shared_ptr<PyTags>>(m, "Tags", R"doc(
Volume tagging (paper section 7): each tagged label gets a transfer function of its own,
by default the base one tinted by the label's colour (its table's, else a palette).

labels: "all" (every label of the map) or ids/names to tag.
untagged: "shown" (with the base transfer function) or "hidden".
colours: {id: (r, g, b) in 0..1 or "#rrggbb"}: the tint of some tags.
transfer_functions: {id: "mr-translucent"}: a transfer function preset of their own.
unclipped: tagged labels the clip objects leave alone.
boundaries: "smooth" (a trilinear vote) or "nearest".
opacity: opacity scale of every tag; opacities: {id: scale} for some.
hidden: tagged labels not shown.
A key of the dicts may also be a name, or a tuple of ids.
)doc")
        .def(py::init([](const py::object& labels, const std::string& untagged,
                         const py::object& colours, const py::object& tfs,
                         const py::object& unclipped, const std::string& boundaries, double opacity,
                         const py::object& opacities, const py::object& hidden) {
                 auto t = std::make_shared<PyTags>();
                 t->labels = labelChoiceFrom(labels, "Tags labels", true);
                 t->untagged = named<scene::Untagged>(untagged, "Tags untagged");
                 t->boundaries = named<scene::TagBoundaries>(boundaries, "Tags boundaries");
                 t->unclipped = labelChoiceFrom(unclipped, "Tags unclipped", false);
                 if (!(std::isfinite(opacity) && opacity >= 0.0 && opacity <= 10.0))
                     throw Error("Tags opacity: must be 0..10");
                 t->opacity = float(opacity);
                 t->colours = labelDict<glm::vec3>(colours, "Tags colours", colourFrom);
                 t->tfs = labelDict<render::TfPreset>(
                     tfs, "Tags transfer_functions", [](const py::handle& v, const std::string& w) {
                         if (!py::isinstance<py::str>(v))
                             throw py::type_error(w + ": expected a transfer function name");
                         return named<render::TfPreset>(v.cast<std::string>(), w);
                     });
                 t->opacities = labelDict<float>(
                     opacities, "Tags opacities", [](const py::handle& v, const std::string& w) {
                         if (!PyFloat_Check(v.ptr()) && !PyIndex_Check(v.ptr()) &&
                             !py::hasattr(v, "__float__"))
                             throw py::type_error(w + ": expected a number, got " +
                                                  std::string(py::repr(v)));
                         const double o = v.cast<double>();
                         if (!(std::isfinite(o) && o >= 0.0 && o <= 10.0))
                             throw Error(w + ": must be 0..10");
                         return float(o);
                     });
                 t->hidden = labelChoiceFrom(hidden, "Tags hidden", false);
                 return t;
             }),
             py::arg("labels") = "all", py::arg("untagged") = "shown",
             py::arg("colours") = py::none(), py::arg("transfer_functions") = py::none(),
             py::arg("unclipped") = py::none(), py::arg("boundaries") = "smooth",
             py::arg("opacity") = 1.0, py::arg("opacities") = py::none(),
             py::arg("hidden") = py::none());
}

void addFade(py::module_& m)
{
    py::class_<PyFade, std::shared_ptr<PyFade>>(m, "Fade", R"doc(
Smooth fading, focus + context (paper section 7): samples inside the focus labels keep their
opacity; outside, it falls smoothly to `context` over `width` mm.

labels: ids or names of the focus. resolution: voxels along the fade field's longest side.
)doc")
        .def(py::init([](const py::object& labels, double width, double context, int resolution) {
                 auto f = std::make_shared<PyFade>();
                 f->labels = labelChoiceFrom(labels, "Fade labels", false);
                 if (f->labels.empty()) throw Error("Fade labels: no labels given");
                 if (!(std::isfinite(width) && width >= 0.1 && width <= 500.0))
                     throw Error("Fade width " + scene::formatNumbers({width}) +
                                 ": must be 0.1..500 mm");
                 if (!(std::isfinite(context) && context >= 0.0 && context <= 1.0))
                     throw Error("Fade context " + scene::formatNumbers({context}) +
                                 ": must be 0..1");
                 if (resolution < 4 || resolution > 1024)
                     throw Error("Fade resolution " + std::to_string(resolution) +
                                 ": must be 4..1024");
                 f->width = float(width);
                 f->context = float(context);
                 f->resolution = resolution;
                 return f;
             }),
             py::arg("labels"), py::arg("width") = 15.0, py::arg("context") = 0.15,
             py::arg("resolution") = 128);
}

} // namespace volclip::python
