#include "SliceView.h"

#include "volclip/core/Error.h"
#include "volclip/render/Trilinear.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace volclip::app {

namespace {

/// The in-plane directions of a view: world axis of the plane's normal, and the unit world
/// directions in which pixel u and v grow.
struct PlaneAxes {
    int normal = 2;
    glm::dvec3 uDirection{0.0};
    glm::dvec3 vDirection{0.0};
    std::array<char, 4> orientation{};
};

PlaneAxes planeAxes(SliceAxis axis)
{
    // RAS: +x is the patient's right, so a radiological picture (patient's right on the
    // picture's left) has u growing towards -x.
    switch (axis) {
    case SliceAxis::Axial: return {2, {-1.0, 0.0, 0.0}, {0.0, -1.0, 0.0}, {'R', 'L', 'A', 'P'}};
    case SliceAxis::Coronal: return {1, {-1.0, 0.0, 0.0}, {0.0, 0.0, -1.0}, {'R', 'L', 'S', 'I'}};
    // Sagittal as 3D Slicer's SetOrientationToSagittal: anterior on the left.
    case SliceAxis::Sagittal: return {0, {0.0, -1.0, 0.0}, {0.0, 0.0, -1.0}, {'A', 'P', 'S', 'I'}};
    }
    VOLCLIP_CHECK(false && "unknown SliceAxis");
}

/// Pixels needed to cover `extentMm`; the tolerance keeps an extent that is a whole number of
/// pixels up to rounding (dims * spacing / spacing) from gaining a spurious extra pixel.
int pixelsCovering(double extentMm, double pixelMm)
{
    return std::max(1, int(std::ceil(extentMm / pixelMm - 1e-6)));
}

std::uint8_t greyOf(double intensity, const render::Window& window)
{
    const double width = window.high - window.low;
    if (!(width > 0.0)) return intensity >= window.low ? 255 : 0;
    const double t = std::clamp((intensity - window.low) / width, 0.0, 1.0);
    return std::uint8_t(std::lround(t * 255.0));
}

/// Pixel centres on the box's faces land on voxel coordinate -0.5 or dims - 0.5 up to rounding;
/// they are inside.
constexpr double kInsideToleranceVoxels = 1e-6;

void blendLabelOverlay(SliceImage& image, const SliceFrame& frame, const LabelOverlay& overlay)
{
    const io::LabelMap& labelMap = *overlay.labels;
    const io::Grid& grid = labelMap.grid;
    VOLCLIP_CHECK(labelMap.labels.size() == grid.voxelCount());
    const float opacity = std::clamp(overlay.opacity, 0.0f, 1.0f);
    if (opacity <= 0.0f || overlay.colourOfLabel.empty()) return;

    // The labels under the pixels, with a one-pixel border so that outline pixels on the
    // raster's edge see the labels beyond it (usually 0: the frame covers the grid's box).
    const int width = frame.size.x + 2;
    const int height = frame.size.y + 2;
    std::vector<std::uint16_t> labelAt(std::size_t(width) * std::size_t(height), 0);
    const glm::dmat4 voxelFromPixel = grid.voxelFromWorld() * frame.worldFromPixel;
    const glm::dvec3 stepU(voxelFromPixel[0]);
    const glm::dvec3 stepV(voxelFromPixel[1]);
    const glm::dvec3 origin(voxelFromPixel[3]);
    for (int row = 0; row < height; ++row) {
        for (int column = 0; column < width; ++column) {
            const glm::dvec3 voxel = origin + double(column - 1) * stepU + double(row - 1) * stepV;
            const glm::dvec3 nearest = glm::floor(voxel + 0.5);
            if (glm::any(glm::lessThan(nearest, glm::dvec3(0.0))) ||
                glm::any(glm::greaterThanEqual(nearest, glm::dvec3(grid.dims))))
                continue;
            const glm::ivec3 i(nearest);
            labelAt[std::size_t(row) * std::size_t(width) + std::size_t(column)] =
                labelMap.labels[grid.index(i.x, i.y, i.z)];
        }
    }

    for (int v = 0; v < frame.size.y; ++v) {
        for (int u = 0; u < frame.size.x; ++u) {
            const std::size_t at = std::size_t(v + 1) * std::size_t(width) + std::size_t(u + 1);
            const std::uint16_t id = labelAt[at];
            if (id >= overlay.colourOfLabel.size()) continue;
            const glm::u8vec4 colour = overlay.colourOfLabel[id];
            if (colour.a == 0) continue;
            if (overlay.outline && labelAt[at - 1] == id && labelAt[at + 1] == id &&
                labelAt[at - std::size_t(width)] == id && labelAt[at + std::size_t(width)] == id)
                continue;
            const float alpha = opacity * float(colour.a) / 255.0f;
            glm::u8vec4& pixel =
                image.rgba[std::size_t(v) * std::size_t(frame.size.x) + std::size_t(u)];
            const glm::vec3 blended =
                glm::vec3(pixel) * (1.0f - alpha) + glm::vec3(glm::u8vec3(colour)) * alpha;
            pixel = glm::u8vec4(glm::u8vec3(glm::round(blended)), 255);
        }
    }
}

} // namespace

const char* sliceAxisName(SliceAxis axis)
{
    switch (axis) {
    case SliceAxis::Axial: return "axial";
    case SliceAxis::Coronal: return "coronal";
    case SliceAxis::Sagittal: return "sagittal";
    }
    VOLCLIP_CHECK(false && "unknown SliceAxis");
}

SliceFrame sliceFrame(const io::Grid& grid, SliceAxis axis, double positionMm)
{
    VOLCLIP_CHECK(grid.dims.x > 0 && grid.dims.y > 0 && grid.dims.z > 0);
    const PlaneAxes axes = planeAxes(axis);

    glm::dvec3 boxMin(std::numeric_limits<double>::infinity());
    glm::dvec3 boxMax(-std::numeric_limits<double>::infinity());
    for (int corner = 0; corner < 8; ++corner) {
        const glm::dvec3 voxel{corner & 1 ? grid.dims.x - 0.5 : -0.5,
                               corner & 2 ? grid.dims.y - 0.5 : -0.5,
                               corner & 4 ? grid.dims.z - 0.5 : -0.5};
        const glm::dvec3 world(grid.worldFromVoxel * glm::dvec4(voxel, 1.0));
        boxMin = glm::min(boxMin, world);
        boxMax = glm::max(boxMax, world);
    }
    const glm::dvec3 spacing = grid.spacingMm();
    const double pixelMm = std::min({spacing.x, spacing.y, spacing.z});
    VOLCLIP_CHECK(pixelMm > 0.0);

    SliceFrame frame;
    frame.axis = axis;
    frame.pixelMm = pixelMm;
    frame.orientation = axes.orientation;
    frame.minPositionMm = boxMin[axes.normal];
    frame.maxPositionMm = boxMax[axes.normal];
    frame.positionMm = std::clamp(positionMm, frame.minPositionMm, frame.maxPositionMm);

    // The directions are signed unit axes, so the box spans [min, max] of the two corners'
    // coordinates along each; the raster is centred on that span.
    const auto firstPixelCentre = [&](const glm::dvec3& direction, int& pixels) {
        const double a = glm::dot(boxMin, direction);
        const double b = glm::dot(boxMax, direction);
        const double extent = std::abs(b - a);
        pixels = pixelsCovering(extent, pixelMm);
        return 0.5 * (a + b) - 0.5 * double(pixels - 1) * pixelMm;
    };
    const double u0 = firstPixelCentre(axes.uDirection, frame.size.x);
    const double v0 = firstPixelCentre(axes.vDirection, frame.size.y);
    glm::dvec3 normal(0.0);
    normal[axes.normal] = 1.0;
    const glm::dvec3 origin =
        u0 * axes.uDirection + v0 * axes.vDirection + frame.positionMm * normal;
    frame.worldFromPixel = glm::dmat4(glm::dvec4(axes.uDirection * pixelMm, 0.0),
                                      glm::dvec4(axes.vDirection * pixelMm, 0.0),
                                      glm::dvec4(normal * pixelMm, 0.0), glm::dvec4(origin, 1.0));
    return frame;
}

glm::dvec3 worldOfPixel(const SliceFrame& frame, glm::dvec2 pixel)
{
    return glm::dvec3(frame.worldFromPixel * glm::dvec4(pixel, 0.0, 1.0));
}

glm::dvec2 pixelOfWorld(const SliceFrame& frame, const glm::dvec3& world)
{
    // The columns are orthogonal, so projecting onto each inverts the in-plane part and drops
    // the distance from the plane.
    const glm::dvec3 fromOrigin = world - glm::dvec3(frame.worldFromPixel[3]);
    const glm::dvec3 u(frame.worldFromPixel[0]);
    const glm::dvec3 v(frame.worldFromPixel[1]);
    return {glm::dot(fromOrigin, u) / glm::dot(u, u), glm::dot(fromOrigin, v) / glm::dot(v, v)};
}

namespace {

/// The voxel of `grid` nearest to `world`, and whether it is one of the grid's (the point within
/// the box of voxel cubes).
bool nearestVoxel(const io::Grid& grid, const glm::dvec3& world, glm::ivec3& voxel)
{
    const glm::dvec3 position(grid.voxelFromWorld() * glm::dvec4(world, 1.0));
    // Far outside (or not a number): no voxel, and no conversion of a huge value to int.
    const glm::dvec3 limit(grid.dims);
    if (!glm::all(glm::greaterThan(position, glm::dvec3(-1.0))) ||
        !glm::all(glm::lessThan(position, limit + 1.0))) {
        voxel = glm::ivec3(-1);
        return false;
    }
    voxel = glm::ivec3(glm::floor(position + 0.5));
    return glm::all(glm::greaterThanEqual(voxel, glm::ivec3(0))) &&
           glm::all(glm::lessThan(voxel, grid.dims));
}

} // namespace

PointReadout readPoint(const io::Volume& volume, const io::LabelMap* labels,
                       const io::LabelTable* table, const glm::dvec3& world)
{
    PointReadout readout;
    readout.worldMm = world;
    readout.insideVolume = nearestVoxel(volume.grid, world, readout.voxel);
    if (readout.insideVolume) {
        const glm::ivec3& v = readout.voxel;
        readout.intensity = volume.intensity(volume.stored[volume.grid.index(v.x, v.y, v.z)]);
    }
    if (!labels) return readout;
    readout.hasLabelMap = true;
    glm::ivec3 voxel;
    readout.insideLabels = nearestVoxel(labels->grid, world, voxel);
    if (!readout.insideLabels) return readout;
    readout.label = labels->labels[labels->grid.index(voxel.x, voxel.y, voxel.z)];
    if (readout.label == 0) return readout;
    readout.labelName = "label " + std::to_string(readout.label);
    if (table) {
        const auto entry = table->entries.find(readout.label);
        if (entry != table->entries.end() && !entry->second.name.empty())
            readout.labelName = entry->second.name;
    }
    return readout;
}

PointReadout readPoint(const scene::Scene& scene, const glm::dvec3& world)
{
    PointReadout readout = readPoint(*scene.volume, scene.labelMap.get(),
                                     scene.labelTable ? &*scene.labelTable : nullptr, world);
    const std::vector<render::Overlay>& overlays = scene.overlays.overlays;
    for (std::size_t i = 0; i < overlays.size(); ++i) {
        PointReadout::OverlayValue entry;
        entry.name = i < scene.spec.overlays.size()
                         ? scene.spec.overlays[i].file.filename().string()
                         : "overlay " + std::to_string(i + 1);
        const render::OverlaySample sample = overlayValueAt(*overlays[i].volume, world);
        if (sample.valid) entry.value = sample.value;
        readout.overlays.push_back(std::move(entry));
    }
    return readout;
}

std::string readoutText(const PointReadout& readout)
{
    // RAS mm with the side each coordinate points to, as PACS viewers write them.
    const glm::dvec3& p = readout.worldMm;
    char text[160];
    std::snprintf(text, sizeof text, "%c %.1f  %c %.1f  %c %.1f mm", p.x < 0 ? 'L' : 'R',
                  std::abs(p.x), p.y < 0 ? 'P' : 'A', std::abs(p.y), p.z < 0 ? 'I' : 'S',
                  std::abs(p.z));
    std::string line = text;
    if (!readout.insideVolume) return line + "  outside the volume";
    std::snprintf(text, sizeof text, "  voxel %d,%d,%d  value %.6g", readout.voxel.x,
                  readout.voxel.y, readout.voxel.z, readout.intensity);
    line += text;
    if (readout.label != 0)
        line += "  " + readout.labelName + " (" + std::to_string(readout.label) + ")";
    for (const PointReadout::OverlayValue& overlay : readout.overlays) {
        if (!overlay.value) continue;
        std::snprintf(text, sizeof text, " %.6g", *overlay.value);
        line += "  " + overlay.name + text;
    }
    return line;
}

std::vector<glm::u8vec4> labelColours(const io::LabelTable* table,
                                      const std::vector<std::uint16_t>& ids)
{
    // Every ID gets its colour, alpha 0, so a viewer can show a hidden label by its alpha alone.
    std::vector<glm::u8vec4> colours(65536);
    for (std::size_t id = 0; id < colours.size(); ++id)
        colours[id] =
            glm::u8vec4(glm::u8vec3(glm::round(io::paletteColour(std::uint16_t(id)) * 255.0f)), 0);
    if (table) {
        for (const auto& [id, entry] : table->entries)
            if (entry.hasColour) colours[id] = glm::u8vec4(entry.colour, 0);
    }
    for (const std::uint16_t id : ids)
        if (id != 0) colours[id].a = 255;
    return colours;
}

void blendOverlays(SliceImage& image, const SliceFrame& frame, const render::OverlaySet& overlays)
{
    VOLCLIP_CHECK(image.size == frame.size);
    struct Stepper {
        const render::Overlay* overlay;
        glm::dvec3 origin, stepU, stepV;
    };
    std::vector<Stepper> steppers;
    for (const render::Overlay& overlay : overlays.overlays) {
        if (!overlay.volume || !(overlay.opacity > 0.0f)) continue;
        const render::OverlayVolume& volume = *overlay.volume;
        VOLCLIP_CHECK(volume.values.size() == volume.grid.voxelCount());
        // Affine, as for the anatomy: each pixel's overlay voxel is the origin plus whole steps.
        const glm::dmat4 voxelFromPixel = volume.grid.voxelFromWorld() * frame.worldFromPixel;
        steppers.push_back({&overlay, glm::dvec3(voxelFromPixel[3]), glm::dvec3(voxelFromPixel[0]),
                            glm::dvec3(voxelFromPixel[1])});
    }
    if (steppers.empty()) return;
    for (int v = 0; v < frame.size.y; ++v) {
        for (int u = 0; u < frame.size.x; ++u) {
            glm::u8vec4& pixel =
                image.rgba[std::size_t(v) * std::size_t(frame.size.x) + std::size_t(u)];
            glm::vec3 colour = glm::vec3(glm::u8vec3(pixel));
            bool touched = false;
            for (const Stepper& s : steppers) {
                const glm::dvec3 voxel = s.origin + double(u) * s.stepU + double(v) * s.stepV;
                const render::OverlaySample sample =
                    render::overlaySampleAt(*s.overlay->volume, glm::vec3(voxel));
                if (!sample.valid) continue;
                const glm::vec4 over = render::overlayColour(*s.overlay, sample.value);
                const float alpha = std::clamp(over.a, 0.0f, 1.0f);
                if (!(alpha > 0.0f)) continue;
                colour = colour * (1.0f - alpha) + glm::vec3(over) * 255.0f * alpha;
                touched = true;
            }
            if (touched)
                pixel = glm::u8vec4(glm::u8vec3(glm::clamp(glm::round(colour), 0.0f, 255.0f)), 255);
        }
    }
}

render::OverlaySample overlayValueAt(const render::OverlayVolume& volume, const glm::dvec3& world)
{
    return render::overlaySampleAt(
        volume, glm::vec3(volume.grid.voxelFromWorld() * glm::dvec4(world, 1.0)));
}

SliceImage renderSlice(const io::Volume& volume, const SliceFrame& frame,
                       const render::Window& window, const LabelOverlay* overlay,
                       const render::OverlaySet* overlays)
{
    const io::Grid& grid = volume.grid;
    VOLCLIP_CHECK(volume.stored.size() == grid.voxelCount());
    VOLCLIP_CHECK(frame.size.x >= 0 && frame.size.y >= 0);

    SliceImage image;
    image.size = frame.size;
    image.rgba.assign(std::size_t(frame.size.x) * std::size_t(frame.size.y),
                      glm::u8vec4(0, 0, 0, 255));

    // voxelFromPixel is affine: each pixel's voxel position is the origin plus whole steps.
    const glm::dmat4 voxelFromPixel = grid.voxelFromWorld() * frame.worldFromPixel;
    const glm::dvec3 stepU(voxelFromPixel[0]);
    const glm::dvec3 stepV(voxelFromPixel[1]);
    const glm::dvec3 origin(voxelFromPixel[3]);
    const glm::dvec3 lower(-0.5 - kInsideToleranceVoxels);
    const glm::dvec3 upper = glm::dvec3(grid.dims) - 0.5 + kInsideToleranceVoxels;
    const glm::ivec3 last = grid.dims - 1;
    const auto texel = [&](glm::ivec3 i) {
        i = glm::clamp(i, glm::ivec3(0), last);
        return float(volume.stored[grid.index(i.x, i.y, i.z)]);
    };

    for (int v = 0; v < frame.size.y; ++v) {
        for (int u = 0; u < frame.size.x; ++u) {
            const glm::dvec3 voxel = origin + double(u) * stepU + double(v) * stepV;
            if (glm::any(glm::lessThan(voxel, lower)) || glm::any(glm::greaterThan(voxel, upper)))
                continue;
            const double stored = render::trilinearAt(glm::vec3(voxel), texel);
            const std::uint8_t grey = greyOf(volume.offset + volume.scale * stored, window);
            image.rgba[std::size_t(v) * std::size_t(frame.size.x) + std::size_t(u)] =
                glm::u8vec4(grey, grey, grey, 255);
        }
    }

    // Labels outline structures: they stay readable over a statistical map, not under it.
    if (overlays) blendOverlays(image, frame, *overlays);
    if (overlay && overlay->labels) blendLabelOverlay(image, frame, *overlay);
    return image;
}

std::vector<Segment2> meshCrossSection(const io::Mesh& mesh, const glm::dmat4& worldFromObject,
                                       const SliceFrame& frame)
{
    const int normal = planeAxes(frame.axis).normal;
    std::vector<glm::dvec3> world(mesh.positions.size());
    std::vector<double> aboveBy(mesh.positions.size());
    for (std::size_t i = 0; i < world.size(); ++i) {
        world[i] = glm::dvec3(worldFromObject * glm::dvec4(glm::dvec3(mesh.positions[i]), 1.0));
        aboveBy[i] = world[i][normal] - frame.positionMm;
    }
    // Always interpolated from the vertex above to the one below, so the two triangles of an
    // edge get the very same point, and a vertex on the plane (aboveBy 0) gives itself exactly.
    const auto crossing = [&](unsigned above, unsigned below) {
        const double t = aboveBy[above] / (aboveBy[above] - aboveBy[below]);
        return world[above] + t * (world[below] - world[above]);
    };

    std::vector<Segment2> segments;
    for (const glm::uvec3& triangle : mesh.triangles) {
        VOLCLIP_CHECK(triangle.x < world.size() && triangle.y < world.size() &&
                      triangle.z < world.size());
        glm::dvec3 up(0.0), down(0.0);
        int crossings = 0;
        for (int edge = 0; edge < 3; ++edge) {
            const unsigned from = triangle[edge];
            const unsigned to = triangle[(edge + 1) % 3];
            const bool fromAbove = aboveBy[from] >= 0.0;
            const bool toAbove = aboveBy[to] >= 0.0;
            if (fromAbove == toAbove) continue;
            // Going round the triangle the contour enters where its edge climbs through the
            // plane and leaves where one descends; a neighbour walks the shared edge the other
            // way, so segments chain head to tail.
            if (fromAbove)
                down = crossing(from, to);
            else
                up = crossing(to, from);
            ++crossings;
        }
        if (crossings == 0 || up == down) continue;
        segments.push_back({pixelOfWorld(frame, up), pixelOfWorld(frame, down)});
    }
    return segments;
}

} // namespace volclip::app
