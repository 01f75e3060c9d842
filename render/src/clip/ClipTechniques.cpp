#include "clip/ClipTechniques.h"

#include "clip/DepthPair.h"
#include "clip/DepthPeel.h"
#include "clip/DepthSingle.h"
#include "clip/VoxelBinary.h"
#include "clip/VoxelDistance.h"

#include "volclip/core/Error.h"

#include <type_traits>

namespace volclip::render {

namespace {

/// A technique's part, from the object, and the clip set when it takes set-wide options.
template <class Part>
std::unique_ptr<ClipPart> make(const ClipObject& object, const ClipSet& clips)
{
    if constexpr (std::is_constructible_v<Part, const ClipObject&, const ClipSet&>)
        return std::make_unique<Part>(object, clips);
    else
        return std::make_unique<Part>(object);
}

/// The row of `technique`, drawn by class Part of the family render/core knows it by.
template <class Part, ClipTechnique technique>
constexpr ClipTechniqueRow row()
{
    static_assert(Part::kFamily == clipTechniqueTraits(technique).family,
                  "a technique's class is of the family of its traits (ClipObject.h)");
    return {technique, Part::kFamily, make<Part>};
}

constexpr ClipTechniqueRow kTable[] = {
    row<DepthSingle, ClipTechnique::DepthSingle>(),
    row<DepthPair, ClipTechnique::DepthPair>(),
    row<DepthPeel, ClipTechnique::DepthPeel>(),
    row<VoxelBinary, ClipTechnique::VoxelBinary>(),
    row<VoxelDistance, ClipTechnique::VoxelDistance>(),
};
static_assert(std::size(kTable) == NameTable<ClipTechnique>::entries.size(),
              "one row per clip technique");

} // namespace

std::span<const ClipTechniqueRow> clipTechniqueTable()
{
    return kTable;
}

std::unique_ptr<ClipPart> makeClipPart(const ClipObject& object, const ClipSet& clips)
{
    for (const ClipTechniqueRow& row : clipTechniqueTable())
        if (row.technique == object.technique) return row.make(object, clips);
    throw InternalError(std::string("no clip part for technique ") +
                        clipTechniqueName(object.technique));
}

} // namespace volclip::render
