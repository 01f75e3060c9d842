#pragma once

#include "volclip/io/LabelMap.h"
#include "volclip/render/Bindings.h"
#include "volclip/render/TransferFunction.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace volclip::render {

/// How the samples of one tag are classified (paper §7, volume tagging).
struct TagStyle {
    std::string name;
    /// The tag's own transfer function; without one, the base transfer function tinted by
    /// `colour` (its colours replaced by `colour` times their luminance).
    std::optional<TransferFunction> tf;
    glm::vec3 colour{1.0f};
    float opacity = 1.0f; ///< scales the transfer function's opacity
    bool visible = true;
    /// false: clip objects do not remove this tag ("keep the tumour while cutting the skull").
    bool clipped = true;
};

// kMaxTags, the most tags one render holds: Bindings.h, the table of limits.

/// A tag volume and its styles.
struct TagSet {
    /// Tag index per voxel on the volume's grid: 0 untagged, i > 0 for styles[i - 1].
    std::shared_ptr<const io::LabelMap> tags;
    std::vector<TagStyle> styles;
    /// The untagged voxels: the base transfer function (`tf` and `colour` are ignored);
    /// `opacity`, `visible` and `clipped` apply.
    TagStyle untagged;
    /// Pick each sample's tag by the trilinear weights of its 8 neighbouring voxels' tags
    /// (smooth boundaries) instead of the nearest voxel's (blocky steps).
    bool smoothBoundaries = true;
    bool empty() const { return !tags; }
    const TagStyle& style(std::uint16_t tag) const { return tag == 0 ? untagged : styles[tag - 1]; }
};

/// Every tag's transfer table over one shared domain (the union of the transfer functions'
/// domains): rows[0] for untagged voxels, rows[i] for tag i. Invisible tags have zero opacity.
struct TagTables {
    std::vector<TransferTable> rows;
};
TagTables bakeTagTables(const TransferFunction& base, const TagSet& tags, int size = 1024);

/// One tag's transfer function as control points: its own, or the base one tinted by its colour,
/// with its opacity scale and visibility applied (for renderers that take a transfer function
/// per label, such as VTK's label-map masks). Tinting is linear in the colour, so it commutes
/// with the interpolation between points.
TransferFunction tagTransferFunction(const TransferFunction& base, const TagStyle& style);

/// The tag at a sample position (voxel index space: voxel centres at integers). Nearest: the
/// closest voxel's. Smooth: the tag whose voxels among the 8 trilinear neighbours have the
/// largest sum of trilinear weights (ties: the first such corner in x, then y, then z order).
/// The GPU ray caster computes the same.
std::uint16_t tagAt(const io::LabelMap& tags, const glm::vec3& voxel, bool smooth);

} // namespace volclip::render
