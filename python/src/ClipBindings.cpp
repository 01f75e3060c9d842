// volclip.Clip: the clip objects and planes a Scene is given.

#include "SceneParts.h"

#include "volclip/segmentation/LabelSelection.h"
#include "volclip/segmentation/MeshCheck.h"

namespace volclip::python {

std::string PyClip::describe() const
{
    switch (kind) {
    case Kind::Labels: {
        std::string text = "labels ";
        std::vector<std::string> parts;
        if (!labels.ids.empty()) parts.push_back(segmentation::formatLabelIds(labels.ids));
        for (const std::string& name : labels.names) parts.push_back(name);
        for (std::size_t i = 0; i < parts.size(); ++i) text += (i ? "," : "") + parts[i];
        return text;
    }
    case Kind::Mesh:
        return mesh ? "mesh of " + std::to_string(mesh->positions.size()) + " vertices, " +
                          std::to_string(mesh->triangles.size()) + " triangles"
                    : "mesh " + meshPath.string();
    case Kind::Shape: return shape.text();
    case Kind::Plane:
        return "plane " + vectorText(plane.pointWorld) + " normal " + vectorText(plane.normalWorld);
    }
    return "?";
}

namespace {

using ClipClass = py::class_<PyClip, std::shared_ptr<PyClip>>;

std::shared_ptr<PyClip> clipOf(PyClip::Kind kind, const std::string& technique,
                               const std::string& mode)
{
    auto clip = std::make_shared<PyClip>();
    clip->kind = kind;
    clip->technique = named<render::ClipTechnique>(technique, "technique");
    clip->mode = named<render::ClipMode>(mode, "mode");
    return clip;
}

void requireMovable(const PyClip& clip)
{
    if (clip.kind == PyClip::Kind::Plane)
        throw Error("a clip plane has no transform: make another Clip.plane(point, normal)");
}

/// A cylinder's axis: "x", "y" or "z", or 0, 1 or 2.
int cylinderAxis(const py::object& axis)
{
    int a = -1;
    if (py::isinstance<py::str>(axis)) {
        const std::string text = axis.cast<std::string>();
        a = text == "x" ? 0 : text == "y" ? 1 : text == "z" ? 2 : -1;
    } else if (PyIndex_Check(axis.ptr())) {
        int overflow = 0;
        const long long v = PyLong_AsLongLongAndOverflow(axis.ptr(), &overflow);
        if (v == -1 && PyErr_Occurred()) throw py::error_already_set();
        a = !overflow && v >= 0 && v <= 2 ? int(v) : -1;
    } else {
        throw py::type_error("Clip.cylinder axis: expected \"x\", \"y\" or \"z\"");
    }
    if (a < 0) throw Error("Clip.cylinder axis: expected \"x\", \"y\" or \"z\" (or 0, 1, 2)");
    return a;
}

/// Clip.labels, mesh, sphere, box, cylinder and plane.
void addClipFactories(ClipClass& clip)
{
    clip.def_static(
            "labels",
            [](const py::object& labels, const std::string& technique, const std::string& mode) {
                auto c = clipOf(PyClip::Kind::Labels, technique, mode);
                c->labels = labelChoiceFrom(labels, "Clip.labels", false);
                if (c->labels.empty()) throw Error("Clip.labels: no labels given");
                return c;
            },
            py::arg("labels"), py::arg("technique") = "depth-peel", py::arg("mode") = "cut",
            R"doc(
The smoothed surface of labels of the scene's label map: ids ([37, 38]) or names of its table
(["Hippocampus_L"]), resolved when the Scene is made.
)doc")
        .def_static(
            "mesh",
            [](const py::object& source, const std::string& technique, const std::string& mode) {
                auto c = clipOf(PyClip::Kind::Mesh, technique, mode);
                if (isPathLike(source)) {
                    c->meshPath = pathFrom(source, "Clip.mesh");
                    requireExists(c->meshPath);
                    return c;
                }
                if (!py::isinstance<py::sequence>(source) || py::len(source) != 2)
                    throw py::type_error(
                        "Clip.mesh: expected a mesh file or (vertices, faces) arrays");
                const py::sequence pair = source.cast<py::sequence>();
                io::Mesh mesh = meshFromArrays(pair[0], pair[1]);
                segmentation::requireClosedManifold(mesh, "Clip.mesh");
                c->mesh = std::make_shared<const io::Mesh>(std::move(mesh));
                return c;
            },
            py::arg("mesh"), py::arg("technique") = "depth-peel", py::arg("mode") = "cut",
            R"doc(
A closed, 2-manifold triangle mesh in world mm: a file (.stl, .obj, .ply, .off) or a tuple
(vertices (N, 3), faces (M, 3) of vertex indices), such as volclip.mesh returns. A mesh with
holes raises volclip.Error (for a file, when the Scene is made).
)doc")
        .def_static(
            "sphere",
            [](const py::object& centre, double radius, const std::string& technique,
               const std::string& mode) {
                auto c = clipOf(PyClip::Kind::Shape, technique, mode);
                c->shape.kind = segmentation::Shape::Kind::Sphere;
                c->shape.centre = vectorFrom(centre, "Clip.sphere centre");
                if (!(std::isfinite(radius) && radius > 0.0))
                    throw Error("Clip.sphere radius: must be > 0");
                c->shape.radiusMm = radius;
                return c;
            },
            py::arg("centre"), py::arg("radius"), py::arg("technique") = "depth-peel",
            py::arg("mode") = "cut", "A sphere: centre (x, y, z) and radius, world mm.")
        .def_static(
            "box",
            [](const py::object& lo, const py::object& hi, const std::string& technique,
               const std::string& mode) {
                auto c = clipOf(PyClip::Kind::Shape, technique, mode);
                c->shape.kind = segmentation::Shape::Kind::Box;
                c->shape.boxMin = vectorFrom(lo, "Clip.box lo");
                c->shape.boxMax = vectorFrom(hi, "Clip.box hi");
                if (glm::any(glm::greaterThanEqual(c->shape.boxMin, c->shape.boxMax)))
                    throw Error("Clip.box: lo " + vectorText(c->shape.boxMin) +
                                " must be below hi " + vectorText(c->shape.boxMax) +
                                " along every axis");
                return c;
            },
            py::arg("lo"), py::arg("hi"), py::arg("technique") = "depth-peel",
            py::arg("mode") = "cut", "An axis-aligned box from corner lo to corner hi, world mm.")
        .def_static(
            "cylinder",
            [](const py::object& centre, double radius, const py::object& axis,
               const std::string& technique, const std::string& mode) {
                auto c = clipOf(PyClip::Kind::Shape, technique, mode);
                c->shape.kind = segmentation::Shape::Kind::Cylinder;
                c->shape.centre = vectorFrom(centre, "Clip.cylinder centre");
                if (!(std::isfinite(radius) && radius > 0.0))
                    throw Error("Clip.cylinder radius: must be > 0");
                c->shape.radiusMm = radius;
                c->shape.axis = cylinderAxis(axis);
                return c;
            },
            py::arg("centre"), py::arg("radius"), py::arg("axis") = "z",
            py::arg("technique") = "depth-peel", py::arg("mode") = "cut",
            "An infinite cylinder along axis \"x\", \"y\" or \"z\" through centre, world mm.")
        .def_static(
            "plane",
            [](const py::object& point, const py::object& normal) {
                auto c = std::make_shared<PyClip>();
                c->kind = PyClip::Kind::Plane;
                c->plane.pointWorld = vectorFrom(point, "Clip.plane point");
                c->plane.normalWorld = vectorFrom(normal, "Clip.plane normal");
                if (glm::length(c->plane.normalWorld) == 0.0)
                    throw Error("Clip.plane normal: must not be zero");
                return c;
            },
            py::arg("point"), py::arg("normal"), R"doc(
A clip plane through point (world mm): the side the normal points to is kept, the other cut
away, whatever the mode and the other clips (at most 6 planes per scene).
)doc");
}

/// Clip.kind, technique, mode, translate, rotate, scale and __repr__.
void addClipProperties(ClipClass& clip)
{
    clip.def_property_readonly(
            "kind",
            [](const PyClip& c) {
                static const char* names[] = {"labels", "mesh", "shape", "plane"};
                return std::string(names[int(c.kind)]);
            },
            "\"labels\", \"mesh\", \"shape\" or \"plane\".")
        .def_property(
            "technique", [](const PyClip& c) { return std::string(nameOf(c.technique)); },
            [](PyClip& c, const std::string& t) {
                c.technique = named<render::ClipTechnique>(t, "technique");
            },
            "The clip technique (a scene takes it when made).")
        .def_property(
            "mode", [](const PyClip& c) { return std::string(nameOf(c.mode)); },
            [](PyClip& c, const std::string& t) { c.mode = named<render::ClipMode>(t, "mode"); },
            "\"cut\" or \"probe\" (read at each render).")
        .def_property(
            "translate",
            [](const PyClip& c) {
                return py::make_tuple(c.translate.x, c.translate.y, c.translate.z);
            },
            [](PyClip& c, const py::object& v) {
                requireMovable(c);
                c.translate = vectorFrom(v, "translate");
            },
            "(x, y, z) mm the clip object is moved by.")
        .def_property(
            "rotate",
            [](const PyClip& c) { return py::make_tuple(c.rotate.x, c.rotate.y, c.rotate.z); },
            [](PyClip& c, const py::object& v) {
                requireMovable(c);
                c.rotate = vectorFrom(v, "rotate");
            },
            "(ax, ay, az) degrees, about x, then y, then z, about the clip objects' centre.")
        .def_property(
            "scale", [](const PyClip& c) { return c.scale; },
            [](PyClip& c, double v) {
                requireMovable(c);
                if (!(std::isfinite(v) && v > 0.0)) throw Error("scale: must be > 0");
                c.scale = v;
            },
            "A factor > 0 about the clip objects' centre.")
        .def("__repr__", [](const PyClip& c) {
            std::string text = "<volclip.Clip " + c.describe();
            if (c.kind != PyClip::Kind::Plane)
                text += std::string(", ") + nameOf(c.technique) + ", " + nameOf(c.mode);
            if (c.moved())
                text += ", translate " + vectorText(c.translate) + ", rotate " +
                        vectorText(c.rotate) + ", scale " + scene::formatNumbers({c.scale});
            return text + ">";
        });
}

} // namespace

void addClip(py::module_& m)
{
    ClipClass clip(m, "Clip", R"doc(
A clip object: labels of the scene's label map, a closed mesh, an analytic shape (sphere, box,
cylinder), or a clip plane. Make one with the static methods; give a list of them to Scene.

technique: depth-single, depth-pair, depth-peel (default; exact for any closed mesh),
    voxel-binary or voxel-distance (docs/clipping.md).
mode: "cut" removes the object's region, "probe" keeps only it. The clips of one scene share
    one mode.
translate, rotate, scale: the affine clip transform (mm; degrees about x, then y, then z; a
    factor), about the centre of the scene's clip objects, applied without re-meshing. The clip
    objects of a scene move together: set the transform on one of them (or the same on all).
    A scene reads them at each render, so changing them moves the clip of an existing scene.
)doc");
    addClipFactories(clip);
    addClipProperties(clip);
}

} // namespace volclip::python
