#include "volclip/render/ClipObject.h"

#include "volclip/io/Error.h"
#include "volclip/render/Trilinear.h"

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

const std::vector<std::string>& clipTechniqueNames()
{
    static const std::vector<std::string> names = [] {
        std::vector<std::string> list;
        for (const auto& entry : kTechniques) list.emplace_back(entry.name);
        return list;
    }();
    return names;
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

float clipVolumeAt(const ClipVolume& volume, const glm::vec3& coordinate, bool nearest)
{
    const glm::ivec3 dims = volume.grid.dims;
    const auto texel = [&](const glm::ivec3& index) -> float {
        if (glm::any(glm::lessThan(index, glm::ivec3(0))) || glm::any(glm::greaterThanEqual(index, dims)))
            return 0.0f; // GL_CLAMP_TO_BORDER with a zero border
        return volume.values[volume.grid.index(index.x, index.y, index.z)] / 255.0f;
    };
    const glm::vec3 u = coordinate * glm::vec3(dims);
    if (nearest) return texel(glm::ivec3(glm::floor(u)));
    return trilinearAt(u - 0.5f, texel);
}

ClipNormalField clipNormalField(const ClipVolume& volume)
{
    ClipNormalField field;
    glm::vec3 low, high;
    clipVolumeInsideBox(volume, low, high);
    if (!glm::all(glm::lessThan(low, high))) return field;
    const glm::ivec3 dims = volume.grid.dims;
    // The box's voxels and one more on each side, so the lookups inside the box interpolate.
    field.first = glm::clamp(glm::ivec3(glm::floor(low * glm::vec3(dims))) - 1, glm::ivec3(0), dims - 1);
    const glm::ivec3 last =
        glm::clamp(glm::ivec3(glm::ceil(high * glm::vec3(dims))) + 1, glm::ivec3(0), dims - 1);
    field.dims = last - field.first + 1;
    field.scale = glm::vec3(dims) / glm::vec3(field.dims);
    field.offset = -glm::vec3(field.first) / glm::vec3(field.dims);
    field.texels.resize(std::size_t(field.dims.x) * field.dims.y * field.dims.z);
    const glm::vec3 h = 1.5f / glm::vec3(dims);
    std::size_t n = 0;
    for (int z = 0; z < field.dims.z; ++z)
        for (int y = 0; y < field.dims.y; ++y)
            for (int x = 0; x < field.dims.x; ++x) {
                const glm::vec3 centre = (glm::vec3(field.first + glm::ivec3(x, y, z)) + 0.5f) / glm::vec3(dims);
                glm::vec3 gradient;
                for (int axis = 0; axis < 3; ++axis) {
                    glm::vec3 step(0.0f);
                    step[axis] = h[axis];
                    // Per texture coordinate (over 2 h, up to the common factor 3): the gradient
                    // that clipWorldGradientFromTexture turns into world space.
                    gradient[axis] = float(dims[axis]) * (clipVolumeAt(volume, centre + step, false) -
                                                          clipVolumeAt(volume, centre - step, false));
                }
                const float length = glm::length(gradient);
                const glm::vec3 unit = length > 0.0f ? gradient / length : glm::vec3(0.0f);
                const glm::ivec3 voxel = field.first + glm::ivec3(x, y, z);
                field.texels[n++] = glm::u8vec4(
                    volume.values[volume.grid.index(voxel.x, voxel.y, voxel.z)],
                    glm::u8vec3(glm::round((0.5f + 0.5f * unit) * 255.0f)));
            }
    return field;
}

glm::vec3 clipNormalAt(const ClipNormalField& field, const glm::vec3& clipCoordinate)
{
    const glm::ivec3 dims = field.dims;
    const auto texel = [&](const glm::ivec3& index) {
        // GL_CLAMP_TO_BORDER with a border of 0.5: no normal outside the field.
        if (glm::any(glm::lessThan(index, glm::ivec3(0))) || glm::any(glm::greaterThanEqual(index, dims)))
            return glm::vec3(0.5f);
        const glm::u8vec4 t = field.texels[(std::size_t(index.z) * dims.y + index.y) * dims.x + index.x];
        return glm::vec3(t.g, t.b, t.a) / 255.0f;
    };
    const glm::vec3 position = (clipCoordinate * field.scale + field.offset) * glm::vec3(dims) - 0.5f;
    return trilinearAt(position, texel) * 2.0f - 1.0f;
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
