#include "volclip/io/Phantom.h"

#include "volclip/core/Error.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace volclip::io {

namespace {

enum Label : std::uint16_t {
    kAir = 0,
    kSkin = 1,
    kSkull = 2,
    kCsf = 3,
    kGreyMatter = 4,
    kWhiteMatter = 5,
    kVentricleL = 6,
    kVentricleR = 7,
    kHippocampusL = 8,
    kHippocampusR = 9,
};

// T1-weighted look: white matter brightest, fluid and bone dark, air black.
constexpr double kIntensity[] = {0.0, 620.0, 90.0, 160.0, 560.0, 820.0, 150.0, 150.0, 540.0, 540.0};

struct Ellipsoid {
    glm::dvec3 centre;
    glm::dvec3 semiAxes;

    bool contains(const glm::dvec3& p) const
    {
        const glm::dvec3 q = (p - centre) / semiAxes;
        return glm::dot(q, q) <= 1.0;
    }
};

// Shapes in units of half the grid size; +x is the subject's right (RAS).
constexpr glm::dvec3 kHeadSemiAxes{0.78, 0.95, 0.85};
constexpr double kSkinInner = 0.94;
constexpr double kSkullInner = 0.87;
constexpr double kCsfInner = 0.83;
constexpr double kGreyInner = 0.66;
const Ellipsoid kVentricleLeft{{-0.13, 0.05, 0.12}, {0.08, 0.30, 0.14}};
const Ellipsoid kVentricleRight{{0.13, 0.05, 0.12}, {0.08, 0.30, 0.14}};
const Ellipsoid kHippocampusLeft{{-0.36, -0.05, -0.28}, {0.08, 0.20, 0.08}};
const Ellipsoid kHippocampusRight{{0.36, -0.05, -0.28}, {0.08, 0.20, 0.08}};

std::uint16_t labelAt(const glm::dvec3& u, double gyri)
{
    const glm::dvec3 q = u / kHeadSemiAxes;
    const double rho2 = glm::dot(q, q);
    if (rho2 > 1.0) return kAir;
    if (rho2 > kSkinInner * kSkinInner) return kSkin;
    if (rho2 > kSkullInner * kSkullInner) return kSkull;
    if (rho2 > kCsfInner * kCsfInner) return kCsf;
    if (kVentricleLeft.contains(u)) return kVentricleL;
    if (kVentricleRight.contains(u)) return kVentricleR;
    if (kHippocampusLeft.contains(u)) return kHippocampusL;
    if (kHippocampusRight.contains(u)) return kHippocampusR;
    const double whiteRadius = kGreyInner + gyri;
    if (rho2 > whiteRadius * whiteRadius) return kGreyMatter;
    return kWhiteMatter;
}

/// Fixed integer hash: texture-like voxel noise that is identical on every run and platform.
double hashNoise(std::uint32_t index)
{
    std::uint32_t h = index * 0x9E3779B1u;
    h ^= h >> 15;
    h *= 0x85EBCA77u;
    h ^= h >> 13;
    return double(h & 0xffffu) / 65535.0 - 0.5;
}

LabelTable phantomTable()
{
    LabelTable table;
    const auto add = [&](std::uint16_t id, const char* name, glm::u8vec3 colour) {
        table.entries[id] = LabelEntry{name, colour, true};
    };
    add(kSkin, "Skin", {230, 180, 150});
    add(kSkull, "Skull", {250, 250, 205});
    add(kCsf, "CSF", {70, 130, 230});
    add(kGreyMatter, "Grey_Matter", {190, 110, 110});
    add(kWhiteMatter, "White_Matter", {235, 235, 235});
    add(kVentricleL, "Ventricle_L", {40, 210, 220});
    add(kVentricleR, "Ventricle_R", {40, 110, 200});
    add(kHippocampusL, "Hippocampus_L", {240, 200, 40});
    add(kHippocampusR, "Hippocampus_R", {220, 100, 30});
    return table;
}

} // namespace

Phantom makePhantom(int size)
{
    VOLCLIP_CHECK(size >= 8 && size <= 1024);
    Phantom phantom;
    Grid grid;
    grid.dims = glm::ivec3(size);
    const double centre = 0.5 * (size - 1);
    grid.worldFromVoxel = glm::dmat4(1.0);
    grid.worldFromVoxel[3] = glm::dvec4(-centre, -centre, -centre, 1.0);

    const double half = 0.5 * size;
    const auto n = static_cast<std::size_t>(size);
    std::vector<double> u(n);
    for (std::size_t i = 0; i < n; ++i) u[i] = (double(i) - centre) / half;
    // Separable smooth factors so the per-voxel work stays a few multiplications.
    std::vector<double> gx(u.size()), gy(u.size()), gz(u.size());
    std::vector<double> sx(u.size()), cy(u.size()), sz(u.size());
    for (std::size_t i = 0; i < u.size(); ++i) {
        gx[i] = std::sin(23.0 * u[i]);
        gy[i] = std::sin(19.0 * u[i] + 0.7);
        gz[i] = std::sin(17.0 * u[i] + 1.3);
        sx[i] = std::sin(3.1 * u[i]);
        cy[i] = std::cos(2.3 * u[i]);
        sz[i] = std::sin(1.7 * u[i] + 0.5);
    }

    Volume& volume = phantom.volume;
    LabelMap& labels = phantom.labels;
    volume.grid = grid;
    labels.grid = grid;
    volume.stored.resize(grid.voxelCount());
    labels.labels.resize(grid.voxelCount());
    std::uint16_t maxStored = 0;
    for (std::size_t k = 0; k < n; ++k) {
        for (std::size_t j = 0; j < n; ++j) {
            for (std::size_t i = 0; i < n; ++i) {
                const std::size_t index = (k * n + j) * n + i;
                const glm::dvec3 p(u[i], u[j], u[k]);
                // Folds of the cortex: the grey/white boundary undulates a little.
                const double gyri = 0.025 * gx[i] * gy[j] * gz[k];
                const std::uint16_t label = labelAt(p, gyri);
                labels.labels[index] = label;
                if (label == kAir) {
                    volume.stored[index] = 0;
                    continue;
                }
                const double shading = 1.0 + 0.04 * sx[i] * cy[j] * sz[k];
                const double bias = 1.0 + 0.05 * p.z;
                const double noise = 1.0 + 0.03 * hashNoise(std::uint32_t(index));
                const double value = kIntensity[label] * shading * bias * noise;
                const auto stored = std::uint16_t(std::clamp(std::round(value), 1.0, 1000.0));
                volume.stored[index] = stored;
                maxStored = std::max(maxStored, stored);
            }
        }
    }
    volume.scale = 1.0;
    volume.offset = 0.0;
    volume.minValue = 0.0;
    volume.maxValue = maxStored;
    volume.sourceType = ScalarType::UInt16;
    phantom.table = phantomTable();
    return phantom;
}

} // namespace volclip::io
