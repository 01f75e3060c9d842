#include "ClipSetup.h"

#include "volclip/io/Error.h"
#include "volclip/io/LabelMap.h"
#include "volclip/io/Mesh.h"
#include "volclip/segmentation/ClipField.h"
#include "volclip/segmentation/LabelSelection.h"
#include "volclip/segmentation/Mask.h"
#include "volclip/segmentation/MeshCheck.h"
#include "volclip/segmentation/Resample.h"
#include "volclip/segmentation/Shape.h"
#include "volclip/segmentation/Surface.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

namespace volclip::app {

namespace {

/// One clip object's source before it becomes meshes and fields.
struct Source {
    std::string name;
    std::shared_ptr<const io::Mesh> mesh;
    // Exactly one of these gives the field.
    std::optional<segmentation::Mask> maskOnClipGrid;
    std::optional<segmentation::Shape> shape;
};

void boundsOf(const io::Mesh& mesh, glm::dvec3& lo, glm::dvec3& hi)
{
    for (const glm::vec3& p : mesh.positions) {
        lo = glm::min(lo, glm::dvec3(p));
        hi = glm::max(hi, glm::dvec3(p));
    }
}

/// "1,2.5,-3" -> its finite numbers, or nothing when a part is not one.
std::optional<std::vector<double>> numberList(const std::string& text)
{
    std::vector<double> values;
    for (std::size_t start = 0; start <= text.size();) {
        const std::size_t end = std::min(text.find(',', start), text.size());
        const std::string part = text.substr(start, end - start);
        std::size_t used = 0;
        try {
            values.push_back(std::stod(part, &used));
        } catch (const std::exception&) {
            return std::nullopt;
        }
        if (used != part.size() || !std::isfinite(values.back())) return std::nullopt;
        start = end + 1;
    }
    return values;
}

} // namespace

std::string formatNumbers(std::initializer_list<double> values)
{
    std::string text;
    for (double v : values) {
        char buffer[32];
        std::snprintf(buffer, sizeof buffer, "%.9g", v);
        text += (text.empty() ? "" : ",") + std::string(buffer);
    }
    return text;
}

glm::dvec3 parseVector(const std::string& text, const std::string& flag)
{
    const auto values = numberList(text);
    if (!values || values->size() != 3)
        throw Error(flag + " " + text + ": expected three numbers X,Y,Z");
    return {(*values)[0], (*values)[1], (*values)[2]};
}

void addClipOptions(CLI::App& command, ClipOptions& options)
{
    command.add_option("--labels", options.labelsPath, "label map, or a 3D Slicer .seg.nrrd (for --clip-labels and --tags)");
    command.add_option("--clip-labels", options.clipLabels,
                       "clip object from these labels, e.g. 37,38 or 41-44");
    command.add_option("--clip-mesh", options.clipMeshes,
                       "clip object from a closed mesh in world mm (.stl .obj .ply .off)");
    command.add_option("--clip-shape", options.clipShapes,
                       "sphere:CX,CY,CZ,R | box:X0,Y0,Z0,X1,Y1,Z1 | cylinder:CX,CY,CZ,R,AXIS");
    command.add_option("--clip-op", options.operations,
                       "union|intersection|difference: how each further clip object joins the "
                       "region (CSG; default union)")
        ->check(CLI::IsMember({"union", "intersection", "difference"}));
    command
        .add_option_function<std::string>(
            "--clip-technique",
            [&options](const std::string& name) {
                options.technique = name;
                for (ClipObjectOptions& object : options.objects) object.technique.clear();
            },
            "depth-single|depth-pair|depth-peel|voxel-binary|voxel-distance (for every clip "
            "object, a preset's too)")
        ->check(CLI::IsMember(render::clipTechniqueNames()));
    command.add_option("--clip-mode", options.mode, "probe keeps the inside, cut removes it")
        ->check(CLI::IsMember({"probe", "cut"}));
    command.add_option("--clip-translate", options.translate, "move the clip object, mm X,Y,Z");
    command.add_option("--clip-rotate", options.rotate, "turn the clip object, degrees AX,AY,AZ");
    command.add_option("--clip-plane", options.planes,
                       "X,Y,Z,NX,NY,NZ: a clip plane through the point (mm) keeping the side the "
                       "normal points to (repeatable, on top of the clip objects)");
    command.add_option("--clip-scale", options.scale, "scale the clip object about its centre")
        ->check(CLI::PositiveNumber);
    command.add_option("--clip-resolution", options.resolution,
                       "voxel techniques: voxels along the clip volume's longest side")
        ->check(CLI::Range(4, 1024));
    command.add_option("--clip-decimate", options.decimate,
                       "fraction of a label surface's triangles kept for clipping (default: "
                       "automatic)")
        ->check(CLI::Range(0.001, 1.0));
    command.add_option("--clip-shading", options.surfaceShading,
                       "light the cut face with the clip surface's normal (on, default) or the "
                       "volume gradient (off)")
        ->check(CLI::IsMember({"on", "off"}));
    command.add_option("--clip-overlay", options.overlay,
                       "draw the clip mesh: translucent (or on), wireframe, or off (default)")
        ->check(CLI::IsMember({"on", "off", "translucent", "wireframe"}));
    command.add_option("--clip-overlay-opacity", options.overlayOpacity,
                       "opacity of the clip overlay (default 0.3)")
        ->check(CLI::Range(0.01, 1.0));
    command.add_option("--clip-peel-layers", options.peelLayers,
                       "depth-peel: most layers per pixel (default 16)")
        ->check(CLI::Range(2, 64));
}

std::vector<ClipObjectOptions> ClipOptions::objectList() const
{
    if (!anyFlagObjects()) {
        if (!operations.empty())
            throw Error("--clip-op needs --clip-labels, --clip-mesh or --clip-shape (a preset's clip "
                        "objects carry their own operations)");
        return objects;
    }
    std::vector<ClipObjectOptions> list;
    if (!clipLabels.empty()) list.push_back({clipLabels, "", "", "union", ""});
    for (const std::string& path : clipMeshes) list.push_back({"", path, "", "union", ""});
    for (const std::string& text : clipShapes) list.push_back({"", "", text, "union", ""});
    if (!operations.empty() && operations.size() + 1 != list.size())
        throw Error("--clip-op: give one operation for each clip object after the first (" +
                    std::to_string(list.size() - 1) + ")");
    for (std::size_t i = 0; i < operations.size(); ++i) list[i + 1].operation = operations[i];
    return list;
}

render::ClipSet buildClipSet(const ClipOptions& options, const io::Volume& volume,
                             const io::LabelMap* labelMap)
{
    render::ClipSet clips;
    if (int(options.planes.size()) > render::kMaxClipPlanes)
        throw Error("--clip-plane: at most " + std::to_string(render::kMaxClipPlanes) + " clip planes");
    for (const std::string& text : options.planes) clips.planes.push_back(parseClipPlane(text, "--clip-plane"));
    // Checked with or without clip objects: a malformed value is a mistake either way.
    const glm::dvec3 translate = parseVector(options.translate, "--clip-translate");
    const glm::dvec3 rotate = parseVector(options.rotate, "--clip-rotate");
    if (!options.any()) return clips;
    const std::vector<ClipObjectOptions> objects = options.objectList();
    if (int(objects.size()) > render::kMaxClipObjects)
        throw Error("at most " + std::to_string(render::kMaxClipObjects) + " clip objects");
    clips.mode = options.mode == "probe" ? render::ClipMode::Probe : render::ClipMode::Cut;
    clips.maxPeelLayers = options.peelLayers;
    clips.surfaceShadingVoxels = options.surfaceShading == "on" ? 3.0f : 0.0f;
    clips.overlayOpacity = options.overlay == "off" ? 0.0f : options.overlayOpacity;
    clips.overlayWireframe = options.overlay == "wireframe";
    const io::Grid clipGrid = options.resolution > 0
                                  ? segmentation::gridWithResolution(volume.grid, options.resolution)
                                  : volume.grid;

    std::vector<Source> sources;
    std::vector<render::ClipTechnique> techniques;
    std::optional<io::LabelMap> read; // --labels, read once for every label object
    for (const ClipObjectOptions& spec : objects) {
        const render::ClipTechnique technique = render::parseClipTechnique(
            spec.technique.empty() ? options.technique : spec.technique);
        techniques.push_back(technique);
        const bool voxel = !render::isDepthTechnique(technique);
        Source source;
        if (!spec.labels.empty()) {
            if (options.labelsPath.empty()) throw Error("--clip-labels needs --labels FILE");
            if (!labelMap) labelMap = &read.emplace(io::readLabelMap(options.labelsPath));
            const io::LabelMap& labels = *labelMap;
            const auto ids = segmentation::parseLabelIds(spec.labels, "--clip-labels");
            segmentation::requirePresent(ids, labels, options.labelsPath);
            source.name = "--clip-labels " + spec.labels;
            segmentation::SurfaceOptions surface;
            surface.smoothIterations = options.smooth;
            // The mesh comes from the label map's own grid; the field from the labels resampled
            // onto the clip grid, so both sit where the labels are in the world.
            io::Mesh mesh =
                segmentation::surfaceFromMask(segmentation::maskOfLabels(labels, ids), surface);
            double keep = options.decimate;
            const std::size_t triangles = mesh.triangles.size();
            if (keep == 0.0 && triangles > kAutomaticClipTriangles &&
                triangles <= kLargestAutomaticDecimation)
                keep = double(kAutomaticClipTriangles) / double(triangles);
            if (keep > 0.0 && keep < 1.0) mesh = segmentation::decimateMesh(mesh, keep);
            source.mesh = std::make_shared<io::Mesh>(std::move(mesh));
            if (voxel)
                source.maskOnClipGrid = segmentation::maskOfLabels(
                    segmentation::resampleNearest(labels, clipGrid), ids);
        } else if (!spec.mesh.empty()) {
            source.name = spec.mesh;
            auto mesh = std::make_shared<io::Mesh>(io::readMesh(spec.mesh));
            segmentation::requireClosedManifold(*mesh, spec.mesh);
            source.mesh = std::move(mesh);
        } else {
            source.name = "--clip-shape " + spec.shape;
            source.shape = segmentation::Shape::parse(spec.shape);
            source.mesh = std::make_shared<io::Mesh>(source.shape->mesh(96));
        }
        sources.push_back(std::move(source));
    }

    // The clip transform turns and scales about the centre of all clip objects.
    glm::dvec3 lo(std::numeric_limits<double>::infinity());
    glm::dvec3 hi(-std::numeric_limits<double>::infinity());
    for (const Source& source : sources) boundsOf(*source.mesh, lo, hi);
    const glm::dmat4 worldFromObject = render::transformAboutCentre(
        0.5 * (lo + hi), translate, rotate, options.scale);

    const glm::dvec3 spacing = clipGrid.spacingMm();
    const float band = float(4.0 * std::min({spacing.x, spacing.y, spacing.z}));
    const glm::dmat4 voxelFromWorld = volume.grid.voxelFromWorld();
    for (std::size_t i = 0; i < sources.size(); ++i) {
        const Source& source = sources[i];
        const render::ClipTechnique technique = techniques[i];
        render::ClipObject object;
        object.technique = technique;
        object.mesh = source.mesh;
        object.worldFromObject = worldFromObject;
        object.operation = render::parseClipOperation(objects[i].operation);
        if (!render::isDepthTechnique(technique)) {
            segmentation::DistanceField field;
            if (source.maskOnClipGrid)
                field = segmentation::distanceFromMask(*source.maskOnClipGrid, band);
            else if (source.shape)
                field = segmentation::distanceFromShape(*source.shape, clipGrid, band);
            else
                field = segmentation::distanceFromMesh(*source.mesh, clipGrid, band);
            const auto clip = segmentation::clipFieldFrom(
                field, technique == render::ClipTechnique::VoxelBinary
                           ? segmentation::ClipFieldKind::Binary
                           : segmentation::ClipFieldKind::Distance);
            object.volume = std::make_shared<render::ClipVolume>(render::ClipVolume{
                clip.grid, clip.values, technique == render::ClipTechnique::VoxelDistance,
                clip.bandMm});
        }
        // A clip object that misses the volume box is allowed, but almost surely a mistake.
        glm::dvec3 objectLo(std::numeric_limits<double>::infinity());
        glm::dvec3 objectHi(-std::numeric_limits<double>::infinity());
        io::Mesh moved = *source.mesh;
        for (glm::vec3& p : moved.positions)
            p = glm::vec3(voxelFromWorld * worldFromObject * glm::dvec4(glm::dvec3(p), 1.0));
        boundsOf(moved, objectLo, objectHi);
        const glm::dvec3 boxHi = glm::dvec3(volume.grid.dims) - 0.5;
        if (glm::any(glm::lessThan(objectHi, glm::dvec3(-0.5))) ||
            glm::any(glm::greaterThan(objectLo, boxHi)))
            std::fprintf(stderr, "volclip: warning: clip object %s lies outside the volume\n",
                         source.name.c_str());
        clips.objects.push_back(std::move(object));
    }
    return clips;
}

render::ClipPlane parseClipPlane(const std::string& text, const std::string& flag)
{
    const auto values = numberList(text);
    if (!values || values->size() != 6)
        throw Error(flag + " " + text + ": expected X,Y,Z,NX,NY,NZ (a point in mm and the normal of "
                    "the side kept)");
    const std::vector<double>& v = *values;
    render::ClipPlane plane{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
    if (glm::length(plane.normalWorld) == 0.0) throw Error(flag + " " + text + ": the normal is zero");
    return plane;
}

glm::dmat4 clipTransform(const ClipOptions& options, const render::ClipSet& clips)
{
    glm::dvec3 lo(std::numeric_limits<double>::infinity());
    glm::dvec3 hi(-std::numeric_limits<double>::infinity());
    for (const render::ClipObject& object : clips.objects)
        if (object.mesh) boundsOf(*object.mesh, lo, hi);
    if (!(lo.x <= hi.x)) return glm::dmat4(1.0);
    return render::transformAboutCentre(0.5 * (lo + hi),
                                        parseVector(options.translate, "--clip-translate"),
                                        parseVector(options.rotate, "--clip-rotate"), options.scale);
}

} // namespace volclip::app
