#include "volclip/render/Tags.h"

#include "volclip/core/Error.h"

#include <algorithm>
#include <cmath>

namespace volclip::render {

namespace {

TransferTable bakeOver(const TransferFunction& tf, int size, double low, double high)
{
    TransferTable table;
    table.domainMin = low;
    table.domainMax = high;
    table.rgba.resize(std::size_t(size));
    for (int i = 0; i < size; ++i)
        table.rgba[std::size_t(i)] =
            glm::vec4(tf.evaluate(low + double(i) / (size - 1) * (high - low)));
    return table;
}

} // namespace

TagTables bakeTagTables(const TransferFunction& base, const TagSet& tags, int size)
{
    VOLCLIP_CHECK(int(tags.styles.size()) <= kMaxTags);
    double low = base.minValue();
    double high = base.maxValue();
    for (const TagStyle& style : tags.styles)
        if (style.tf) {
            low = std::min(low, style.tf->minValue());
            high = std::max(high, style.tf->maxValue());
        }
    if (!(high > low)) high = low + 1.0;
    const TransferTable baseTable = bakeOver(base, size, low, high);
    TagTables tables;
    tables.rows.reserve(tags.styles.size() + 1);
    for (std::size_t row = 0; row <= tags.styles.size(); ++row) {
        const TagStyle& style = row == 0 ? tags.untagged : tags.styles[row - 1];
        TransferTable table =
            row > 0 && style.tf ? bakeOver(*style.tf, size, low, high) : baseTable;
        const bool tint = row > 0 && !style.tf;
        for (glm::vec4& entry : table.rgba) {
            if (tint) {
                const float luminance = 0.299f * entry.r + 0.587f * entry.g + 0.114f * entry.b;
                entry = glm::vec4(style.colour * luminance, entry.a);
            }
            entry.a = style.visible ? std::min(entry.a * style.opacity, 1.0f) : 0.0f;
        }
        tables.rows.push_back(std::move(table));
    }
    return tables;
}

TransferFunction tagTransferFunction(const TransferFunction& base, const TagStyle& style)
{
    TransferFunction tf = style.tf ? *style.tf : base;
    for (TfPoint& point : tf.points) {
        if (!style.tf) {
            const double luminance =
                0.299 * point.colour.r + 0.587 * point.colour.g + 0.114 * point.colour.b;
            point.colour = glm::dvec3(style.colour) * luminance;
        }
        point.opacity = style.visible ? std::min(point.opacity * style.opacity, 1.0) : 0.0;
    }
    return tf;
}

std::uint16_t tagAt(const io::LabelMap& tags, const glm::vec3& voxel, bool smooth)
{
    const glm::ivec3 last = tags.grid.dims - 1;
    const auto at = [&](const glm::ivec3& index) {
        const glm::ivec3 i = glm::clamp(index, glm::ivec3(0), last);
        return tags.labels[tags.grid.index(i.x, i.y, i.z)];
    };
    if (!smooth) return at(glm::ivec3(glm::floor(voxel + 0.5f)));
    const glm::vec3 floorVoxel = glm::floor(voxel);
    const glm::ivec3 base(floorVoxel);
    const glm::vec3 f = voxel - floorVoxel;
    std::uint16_t corner[8];
    float weight[8];
    for (int c = 0; c < 8; ++c) {
        const glm::ivec3 o{c & 1, (c >> 1) & 1, (c >> 2) & 1};
        corner[c] = at(base + o);
        weight[c] = (o.x ? f.x : 1.0f - f.x) * (o.y ? f.y : 1.0f - f.y) * (o.z ? f.z : 1.0f - f.z);
    }
    std::uint16_t best = corner[0];
    float bestWeight = -1.0f;
    for (int c = 0; c < 8; ++c) {
        float sum = 0.0f;
        for (int d = 0; d < 8; ++d)
            if (corner[d] == corner[c]) sum += weight[d];
        if (sum > bestWeight) {
            bestWeight = sum;
            best = corner[c];
        }
    }
    return best;
}

} // namespace volclip::render
