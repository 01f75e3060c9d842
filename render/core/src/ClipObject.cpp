#include "volclip/render/ClipObject.h"

#include "volclip/core/Error.h"
#include "volclip/render/Trilinear.h"

#include <glm/gtc/matrix_transform.hpp>

namespace volclip::render {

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
        if (glm::any(glm::lessThan(index, glm::ivec3(0))) ||
            glm::any(glm::greaterThanEqual(index, dims)))
            return 0.0f; // GL_CLAMP_TO_BORDER with a zero border
        return volume.values[volume.grid.index(index.x, index.y, index.z)] / 255.0f;
    };
    const glm::vec3 u = coordinate * glm::vec3(dims);
    if (nearest) return texel(glm::ivec3(glm::floor(u)));
    return trilinearAt(u - 0.5f, texel);
}

ClipBoxField clipBoxField(const ClipVolume& volume)
{
    ClipBoxField field;
    glm::vec3 low, high;
    clipVolumeInsideBox(volume, low, high);
    if (!glm::all(glm::lessThan(low, high))) return field;
    const glm::ivec3 dims = volume.grid.dims;
    field.first = glm::clamp(glm::ivec3(glm::floor(low * glm::vec3(dims))) - kClipBoxMargin,
                             glm::ivec3(0), dims - 1);
    const glm::ivec3 last = glm::clamp(
        glm::ivec3(glm::ceil(high * glm::vec3(dims))) + kClipBoxMargin, glm::ivec3(0), dims - 1);
    field.dims = last - field.first + 1;
    field.scale = glm::vec3(dims) / glm::vec3(field.dims);
    field.offset = -glm::vec3(field.first) / glm::vec3(field.dims);
    field.values.reserve(std::size_t(field.dims.x) * field.dims.y * field.dims.z);
    for (int z = field.first.z; z <= last.z; ++z)
        for (int y = field.first.y; y <= last.y; ++y) {
            const std::uint8_t* row = &volume.values[volume.grid.index(field.first.x, y, z)];
            field.values.insert(field.values.end(), row, row + field.dims.x);
        }
    return field;
}

glm::vec3 clipVolumeGradient(const ClipVolume& volume, const glm::vec3& coordinate)
{
    const glm::vec3 dims(volume.grid.dims);
    glm::vec3 gradient;
    for (int axis = 0; axis < 3; ++axis) {
        glm::vec3 step(0.0f);
        step[axis] = kClipGradientReach / dims[axis];
        // Per texture coordinate, up to the common factor 2 kClipGradientReach.
        gradient[axis] = dims[axis] * (clipVolumeAt(volume, coordinate + step, false) -
                                       clipVolumeAt(volume, coordinate - step, false));
    }
    return gradient;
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
