#include "Scene.h"
#include "Preset.h"

#include "volclip/io/Error.h"
#include "volclip/io/Phantom.h"
#include "volclip/render/RayCaster.h"
#include "volclip/segmentation/Resample.h"

#include <charconv>
#include <cstdio>

namespace volclip::app {

void addSceneOptions(CLI::App& command, SceneOptions& options)
{
    command.add_option_function<std::string>(
        "--preset",
        [&options](const std::string& value) {
            const std::filesystem::path file = findPreset(value);
            applyPreset(file, options);
            options.presetPath = file.string();
        },
        "a saved scene (JSON, docs/presets.md) or the name of a shipped one; flags given "
        "besides it override its values");
    command.add_option("--volume", options.volumePath,
                       "MR volume (NIfTI, NRRD, MetaImage, DICOM file or folder); default: the demo "
                       "volume");
    command.add_option("--frame", options.frame,
                       "of a 4D volume (time series, diffusion), the frame to show, from 0 "
                       "(default 0, with a warning)")
        ->check(CLI::NonNegativeNumber);
    command.add_option("--series", options.series,
                       "of a DICOM folder with several series, the one to show: N (from 1, as "
                       "`volclip info FOLDER` lists them) or its SeriesInstanceUID");
    command
        .add_option_function<std::string>(
            "--tf",
            [&options](const std::string& name) {
                options.tf.preset = name;
                options.tf.custom.reset(); // over a preset's control points too
            },
            "transfer function preset")
        ->check(CLI::IsMember(render::transferFunctionPresetNames()));
    command.add_option("--window", options.tf.window, "intensity window width, scanner units")
        ->check(CLI::PositiveNumber);
    command.add_option("--level", options.tf.level, "intensity window centre, scanner units");
    command.add_option("--size", options.size, "image size WxH (default 512x512)");
    command.add_option("--azimuth", options.azimuthDeg, "camera azimuth, degrees");
    command.add_option("--elevation", options.elevationDeg, "camera elevation, degrees")
        ->check(CLI::Range(-90.0, 90.0));
    command.add_option("--zoom", options.zoom, "camera zoom factor")->check(CLI::PositiveNumber);
    command.add_option("--step", options.stepVoxels, "sample distance in voxels (default 0.5)")
        ->check(CLI::Range(0.01, 8.0));
    command.add_option("--shading", options.shading, "gradient shading on|off")
        ->check(CLI::IsMember({"on", "off"}));
    command.add_option("--background", options.background,
                       "background colour R,G,B in 0..1 or #rrggbb (default black)");
    command.add_option("--camera-target", options.target,
                       "the point the camera orbits and looks at, X,Y,Z world mm (default: the "
                       "volume's centre)");
    command.add_option("--view-up", options.viewUp,
                       "world direction shown up, X,Y,Z (default 0,0,1: superior)");
    addClipOptions(command, options.clip);
    addTagOptions(command, options.tags);
    addFadeOptions(command, options.fade);
}

void uploadScene(render::RayCaster& rayCaster, const Scene& scene)
{
    rayCaster.setTransferFunction(scene.tf);
    rayCaster.setClipSet(scene.clips);
    rayCaster.setTagSet(scene.tags);
    rayCaster.setFade(scene.fade);
}

std::filesystem::path demoVolumePath()
{
    const std::filesystem::path colin = "/usr/share/mricron/templates/ch2.nii.gz";
    return std::filesystem::exists(colin) ? colin : std::filesystem::path{};
}

glm::ivec2 parseSize(const std::string& text, const std::string& flag)
{
    const auto x = text.find_first_of("xX");
    glm::ivec2 size{0};
    bool ok = x != std::string::npos;
    if (ok) {
        const char* begin = text.data();
        const char* end = begin + text.size();
        const auto w = std::from_chars(begin, begin + x, size.x);
        const auto h = std::from_chars(begin + x + 1, end, size.y);
        ok = w.ec == std::errc{} && w.ptr == begin + x && h.ec == std::errc{} && h.ptr == end;
    }
    if (!ok) throw Error(flag + " " + text + ": expected WIDTHxHEIGHT, for example 512x512");
    if (size.x < 1 || size.y < 1 || size.x > 16384 || size.y > 16384)
        throw Error(flag + " " + text + ": width and height must be between 1 and 16384");
    return size;
}

glm::vec3 parseColour(const std::string& text, const std::string& flag)
{
    const auto fail = [&] {
        return Error(flag + " " + text + ": expected R,G,B with each in 0..1, or #rrggbb");
    };
    glm::vec3 colour{0.0f};
    if (text.size() == 7 && text[0] == '#') {
        for (int c = 0; c < 3; ++c) {
            unsigned value = 0;
            const char* begin = text.data() + 1 + 2 * c;
            const auto result = std::from_chars(begin, begin + 2, value, 16);
            if (result.ec != std::errc{} || result.ptr != begin + 2) throw fail();
            colour[c] = float(value) / 255.0f;
        }
        return colour;
    }
    std::size_t start = 0;
    for (int c = 0; c < 3; ++c) {
        const std::size_t end = c < 2 ? text.find(',', start) : text.size();
        if (end == std::string::npos) throw fail();
        const std::string part = text.substr(start, end - start);
        std::size_t used = 0;
        try {
            colour[c] = std::stof(part, &used);
        } catch (const std::exception&) {
            throw fail();
        }
        if (used != part.size() || !(colour[c] >= 0.0f && colour[c] <= 1.0f)) throw fail();
        start = end + 1;
    }
    return colour;
}

render::Window defaultWindow(const io::Volume& volume)
{
    render::Window window{volume.minValue, volume.percentile(0.999)};
    if (!(window.high > window.low)) window.high = std::max(volume.maxValue, window.low + 1.0);
    return window;
}

/// A label map that lies wholly outside the volume cannot clip, tag or fade any of it: most
/// likely a map of another subject or space, so it is refused rather than ignored.
void requireOverlap(const io::Grid& volume, const io::Grid& labels, const std::string& labelsPath)
{
    glm::dvec3 volumeLow, volumeHigh, labelsLow, labelsHigh;
    volume.worldBox(volumeLow, volumeHigh);
    labels.worldBox(labelsLow, labelsHigh);
    if (glm::all(glm::lessThan(labelsLow, volumeHigh)) && glm::all(glm::lessThan(volumeLow, labelsHigh)))
        return;
    throw Error(labelsPath + ": the label map's grid (world box " + formatNumbers({labelsLow.x, labelsLow.y, labelsLow.z}) + " to " +
                formatNumbers({labelsHigh.x, labelsHigh.y, labelsHigh.z}) + " mm) does not overlap the volume's (" +
                formatNumbers({volumeLow.x, volumeLow.y, volumeLow.z}) + " to " + formatNumbers({volumeHigh.x, volumeHigh.y, volumeHigh.z}) +
                " mm): is it of another subject or space?");
}

Scene loadScene(const SceneOptions& options)
{
    Scene scene;
    const glm::ivec2 size = parseSize(options.size, "--size");
    std::filesystem::path path = options.volumePath;
    if (path.empty()) path = demoVolumePath();
    if (path.empty()) {
        scene.volume = io::makePhantom().volume;
        scene.volumeName = "phantom";
    } else {
        const io::RawImage raw = io::readImage(path, io::ImageReadOptions{options.frame.value_or(0), options.series});
        if (raw.frames > 1 && !options.frame)
            std::fprintf(stderr,
                         "volclip: warning: %s has %d frames (4D); showing frame 0 (--frame N "
                         "picks another)\n",
                         path.c_str(), raw.frames);
        scene.volume = io::volumeFromRaw(raw, path.string());
        scene.volumeName = path.string();
        const glm::ivec3 dims = scene.volume.grid.dims;
        if (glm::any(glm::greaterThan(dims, glm::ivec3(kMaxVolumeSide)))) {
            scene.volume = segmentation::downsampledToFit(scene.volume, kMaxVolumeSide);
            const glm::ivec3 fit = scene.volume.grid.dims;
            std::fprintf(stderr,
                         "volclip: warning: %s has %dx%dx%d voxels, more than %d along an axis "
                         "(the largest 3D texture every OpenGL 4.5 GPU holds); showing it "
                         "downsampled to %dx%dx%d (blocks of voxels averaged)\n",
                         path.c_str(), dims.x, dims.y, dims.z, kMaxVolumeSide, fit.x, fit.y, fit.z);
        }
    }
    scene.window = defaultWindow(scene.volume);
    if (options.tf.window || options.tf.level) {
        const double width = options.tf.window.value_or(scene.window.high - scene.window.low);
        const double level = options.tf.level.value_or(0.5 * (scene.window.low + scene.window.high));
        scene.window = render::Window::fromWidthLevel(width, level);
    }
    if (options.tf.custom && (options.tf.window || options.tf.level))
        throw Error("--window/--level: the preset's transfer function has control points in "
                    "scanner units; give --tf NAME too to lay a preset over a window");
    scene.tf = options.tf.resolve(scene.window, "--tf");
    scene.camera = render::OrbitCamera::framing(scene.volume.grid);
    scene.camera.azimuthDeg = options.azimuthDeg;
    scene.camera.elevationDeg = options.elevationDeg;
    scene.camera.zoom = options.zoom;
    const glm::dvec3 up = parseVector(options.viewUp, "--view-up");
    // The view direction at azimuth 0 is anterior; an up along it leaves no picture plane.
    if (glm::length(glm::cross(up, scene.camera.front)) < 1e-6 * glm::length(up) ||
        glm::length(up) == 0.0)
        throw Error("--view-up " + options.viewUp + ": must not be zero or point along the " +
                    "view direction (0,1,0)");
    scene.camera.viewUp = up;
    if (!options.target.empty()) scene.camera.target = parseVector(options.target, "--camera-target");
    scene.settings.size = size;
    scene.settings.stepVoxels = options.stepVoxels;
    scene.settings.shading = options.shading.empty() ? scene.tf.shading : options.shading == "on";
    scene.settings.background = parseColour(options.background, "--background");
    // The label map once for every part of the scene that reads it.
    const std::string& labelsPath = options.clip.labelsPath;
    if (!labelsPath.empty()) {
        scene.labelMap = std::make_shared<const io::LabelMap>(io::readLabelMap(labelsPath));
        requireOverlap(scene.volume.grid, scene.labelMap->grid, labelsPath);
        scene.labelTable = options.tags.labelTable.empty()
                               ? io::findLabelTableBeside(labelsPath)
                               : io::readLabelTable(options.tags.labelTable);
    }
    const io::LabelMap* labelMap = scene.labelMap.get();
    scene.clips = buildClipSet(options.clip, scene.volume, labelMap);
    scene.tags = buildTagSet(options.tags, labelsPath, scene.volume, scene.window, labelMap);
    scene.fade = buildFadeField(options.fade, labelsPath, scene.volume, labelMap);
    return scene;
}

} // namespace volclip::app
