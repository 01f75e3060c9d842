#include "volclip/render/Bindings.h"

#include "volclip/render/ClipObject.h"

#include <cctype>

namespace volclip::render {

namespace {

const char* kindPrefix(BindingKind kind)
{
    switch (kind) {
    case BindingKind::TextureUnit: return "VOLCLIP_UNIT_";
    case BindingKind::ImageUnit: return "VOLCLIP_IMAGE_";
    case BindingKind::StorageBuffer: return "VOLCLIP_BUFFER_";
    case BindingKind::VertexAttribute: return "VOLCLIP_ATTRIBUTE_";
    case BindingKind::FragmentOutput: return "VOLCLIP_OUTPUT_";
    }
    return "VOLCLIP_";
}

/// One #define per entry of an enum's name table: `prefix` + its name, its value.
template <class Enum>
void addEnumValues(const char* prefix, std::vector<std::string>& lines)
{
    for (const auto& entry : NameTable<Enum>::entries)
        lines.push_back(prefix + shaderToken(entry.name) + " " + std::to_string(int(entry.value)));
}

std::vector<std::string> makePrelude()
{
    // Unsigned constants carry the 'u' the shaders compare them with.
    std::vector<std::string> lines = {
        "VOLCLIP_MAX_CLIP_OBJECTS " + std::to_string(kMaxClipObjects),
        "VOLCLIP_MAX_CLIP_PLANES " + std::to_string(kMaxClipPlanes),
        "VOLCLIP_TAG_PAIR_BITS " + std::to_string(kTagPairBits) + "u",
        "VOLCLIP_TAG_PAIR_MASK " + std::to_string(kMaxSlicePairTags) + "u",
        "VOLCLIP_CLIP_BLOCK_VOXELS " + std::to_string(kClipBlockVoxels),
        "VOLCLIP_LAYER_SORT_GROUP_SIZE " + std::to_string(kLayerSortGroupSize),
        "VOLCLIP_OCCUPIED_UNTAGGED " + std::to_string(kOccupiedUntagged) + "u",
        "VOLCLIP_OCCUPIED_TAGGED " + std::to_string(kOccupiedTagged) + "u",
        "VOLCLIP_OCCUPIED_HAS_TAG " + std::to_string(kOccupiedHasTag) + "u",
        "VOLCLIP_OCCUPIED_OVERLAY " + std::to_string(kOccupiedOverlay) + "u",
        "VOLCLIP_OCCUPIED_OVERLAY_ON_TOP " + std::to_string(kOccupiedOverlayOnTop) + "u",
        "VOLCLIP_MAX_OVERLAYS " + std::to_string(kMaxOverlays),
        "VOLCLIP_COLOUR_MAP_SIZE " + std::to_string(kColourMapSize),
    };
    for (const BindingRow& row : kBindings)
        lines.push_back(bindingDefineName(row) + " " + std::to_string(bindingNumber(row.binding)));
    addEnumValues<ClipTechnique>("VOLCLIP_TECHNIQUE_", lines);
    addEnumValues<ClipOperation>("VOLCLIP_OPERATION_", lines);
    return lines;
}

} // namespace

std::string bindingDefineName(const BindingRow& row)
{
    return kindPrefix(row.kind) + std::string(row.name);
}

std::string shaderToken(const char* name)
{
    std::string token;
    for (const char* c = name; *c != '\0'; ++c)
        token += std::isalnum(static_cast<unsigned char>(*c))
                     ? char(std::toupper(static_cast<unsigned char>(*c)))
                     : '_';
    return token;
}

const std::vector<std::string>& shaderPrelude()
{
    static const std::vector<std::string> prelude = makePrelude();
    return prelude;
}

} // namespace volclip::render
