#include "volclip/render/ClipObject.h"

#include "volclip/io/Error.h"

#include <glm/gtc/matrix_transform.hpp>

namespace volclip::render {

namespace {

struct TechniqueName {
    ClipTechnique technique;
    const char* name;
};

constexpr TechniqueName kTechniques[] = {
    {ClipTechnique::DepthSingle, "depth-single"},   {ClipTechnique::DepthPair, "depth-pair"},
    {ClipTechnique::DepthPeel, "depth-peel"},       {ClipTechnique::VoxelBinary, "voxel-binary"},
    {ClipTechnique::VoxelDistance, "voxel-distance"},
};

} // namespace

ClipTechnique parseClipTechnique(const std::string& name)
{
    std::string known;
    for (const auto& entry : kTechniques) {
        if (name == entry.name) return entry.technique;
        known += std::string(known.empty() ? "" : ", ") + entry.name;
    }
    throw Error("--clip-technique " + name + ": unknown technique (known: " + known + ")");
}

const char* clipTechniqueName(ClipTechnique technique)
{
    for (const auto& entry : kTechniques)
        if (entry.technique == technique) return entry.name;
    return "?";
}

ClipOperation parseClipOperation(const std::string& name)
{
    if (name == "union") return ClipOperation::Union;
    if (name == "intersection") return ClipOperation::Intersection;
    if (name == "difference") return ClipOperation::Difference;
    throw Error("--clip-op " + name + ": unknown operation (known: union, intersection, difference)");
}

bool isDepthTechnique(ClipTechnique technique)
{
    return technique == ClipTechnique::DepthSingle || technique == ClipTechnique::DepthPair ||
           technique == ClipTechnique::DepthPeel;
}

void clipVolumeInsideBox(const ClipVolume& volume, glm::vec3& low, glm::vec3& high)
{
    const glm::ivec3 dims = volume.grid.dims;
    glm::ivec3 lo = dims;
    glm::ivec3 hi(-1);
    for (int z = 0; z < dims.z; ++z)
        for (int y = 0; y < dims.y; ++y) {
            const std::uint8_t* row = &volume.values[volume.grid.index(0, y, z)];
            for (int x = 0; x < dims.x; ++x)
                if (row[x] >= 128) {
                    lo = glm::min(lo, glm::ivec3(x, y, z));
                    hi = glm::max(hi, glm::ivec3(x, y, z));
                }
        }
    low = glm::vec3(1.0f);
    high = glm::vec3(0.0f);
    if (!glm::all(glm::lessThanEqual(lo, hi))) return;
    low = glm::vec3(lo - 1) / glm::vec3(dims);
    high = glm::vec3(hi + 2) / glm::vec3(dims);
}

glm::dmat4 transformAboutCentre(const glm::dvec3& centreWorld, const glm::dvec3& translateMm,
                                const glm::dvec3& rotateDeg, double scale)
{
    glm::dmat4 m = glm::translate(glm::dmat4(1.0), centreWorld + translateMm);
    m = glm::rotate(m, glm::radians(rotateDeg.z), glm::dvec3(0.0, 0.0, 1.0));
    m = glm::rotate(m, glm::radians(rotateDeg.y), glm::dvec3(0.0, 1.0, 0.0));
    m = glm::rotate(m, glm::radians(rotateDeg.x), glm::dvec3(1.0, 0.0, 0.0));
    m = glm::scale(m, glm::dvec3(scale));
    return glm::translate(m, -centreWorld);
}

} // namespace volclip::render
