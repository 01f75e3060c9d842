#include "volclip/segmentation/ClipField.h"

#include "volclip/core/ParallelFor.h"
#include "volclip/core/Error.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace volclip::segmentation {

namespace {

constexpr float kFar = std::numeric_limits<float>::infinity();
constexpr int kLinesPerChunk = 8;

/// Scratch space of the 1D transform, one per thread.
struct LowerEnvelope {
    std::vector<int> apex;    // sample index of each parabola of the envelope
    std::vector<double> from; // where each parabola starts to be the lowest
    std::vector<float> line;  // the input line, copied out of the volume
};

/// 1D squared Euclidean distance transform of Felzenszwalb & Huttenlocher, "Distance Transforms
/// of Sampled Functions" (Theory of Computing 2012): out(p) = min_q ((p - q) h)^2 + f(q), the
/// lower envelope of the parabolas rooted at the samples, built left to right in linear time.
/// Samples at kFar root no parabola, so an all-far line stays far.
void squaredDistance1d(LowerEnvelope& s, int n, double h, float* out, std::size_t stride)
{
    s.apex.resize(std::size_t(n));
    s.from.resize(std::size_t(n) + 1);
    const float* f = s.line.data();
    int top = -1;
    auto rise = [&](int q) { return double(f[q]) + (q * h) * (q * h); };
    for (int q = 0; q < n; ++q) {
        if (f[q] == kFar) continue;
        if (top < 0) {
            top = 0;
            s.apex[0] = q;
            s.from[0] = -std::numeric_limits<double>::infinity();
            s.from[1] = std::numeric_limits<double>::infinity();
            continue;
        }
        // Pop the parabolas that q's hides; the first starts at -inf and is never popped.
        double meet = 0.0;
        while (true) {
            const int r = s.apex[std::size_t(top)];
            meet = (rise(q) - rise(r)) / (2.0 * h * (q - r));
            if (meet > s.from[std::size_t(top)]) break;
            --top;
        }
        ++top;
        s.apex[std::size_t(top)] = q;
        s.from[std::size_t(top)] = meet;
        s.from[std::size_t(top) + 1] = std::numeric_limits<double>::infinity();
    }
    if (top < 0) {
        for (int p = 0; p < n; ++p) out[std::size_t(p) * stride] = kFar;
        return;
    }
    int piece = 0;
    for (int p = 0; p < n; ++p) {
        while (s.from[std::size_t(piece) + 1] < p * h) ++piece;
        const int q = s.apex[std::size_t(piece)];
        const double offset = (p - q) * h;
        out[std::size_t(p) * stride] = float(offset * offset + double(f[q]));
    }
}

/// The separable 3D transform (F&H §3): 1D transforms along x, then y, then z, each on the
/// previous result, with each axis's own spacing; exact Euclidean for orthogonal axes.
void squaredDistance3d(std::vector<float>& field, const glm::ivec3& dims, const glm::dvec3& h)
{
    const std::size_t nx = std::size_t(dims.x), ny = std::size_t(dims.y);
    auto alongAxis = [&](int axis) {
        const int length = dims[axis];
        const std::size_t stride = axis == 0 ? 1 : axis == 1 ? nx : nx * ny;
        // Lines of x and y run inside one z slice: chunk by slice. Lines of z: chunk by row j.
        const int outer = axis == 2 ? dims.y : dims.z;
        parallelForChunks(outer, kLinesPerChunk, [&](int begin, int end) {
            LowerEnvelope scratch;
            scratch.line.resize(std::size_t(length));
            for (int o = begin; o < end; ++o) {
                const int inner = axis == 0 ? dims.y : dims.x;
                for (int m = 0; m < inner; ++m) {
                    std::size_t first = 0;
                    if (axis == 0) first = (std::size_t(o) * ny + std::size_t(m)) * nx;
                    if (axis == 1) first = std::size_t(o) * nx * ny + std::size_t(m);
                    if (axis == 2) first = std::size_t(o) * nx + std::size_t(m);
                    float* line = field.data() + first;
                    for (int p = 0; p < length; ++p)
                        scratch.line[std::size_t(p)] = line[p * stride];
                    squaredDistance1d(scratch, length, h[axis], line, stride);
                }
            }
        });
    };
    alongAxis(0);
    alongAxis(1);
    alongAxis(2);
}

} // namespace

DistanceField distanceFromMask(const Mask& mask, float bandMm)
{
    VOLCLIP_CHECK(bandMm > 0.0f);
    VOLCLIP_CHECK(mask.inside.size() == mask.grid.voxelCount());
    const std::size_t count = mask.grid.voxelCount();
    const glm::dvec3 spacing = mask.grid.spacingMm();

    // Squared distance of every voxel centre to the nearest inside centre, and to the nearest
    // outside centre: zero on the voxels themselves, the other side starts far.
    std::vector<float> toInside(count), toOutside(count);
    for (std::size_t v = 0; v < count; ++v) {
        toInside[v] = mask.inside[v] ? 0.0f : kFar;
        toOutside[v] = mask.inside[v] ? kFar : 0.0f;
    }
    squaredDistance3d(toInside, mask.grid.dims, spacing);
    squaredDistance3d(toOutside, mask.grid.dims, spacing);

    // The mask says nothing about where between an inside and an outside centre the surface is;
    // we put it midway, as a voxelization by centre sampling implies. Across a face that is half
    // the step, so both sides are pulled in by half the smallest spacing h: the zero level sits
    // midway between face neighbours on the finest axis, and every boundary voxel keeps its side
    // (its distance to the other side is at least h). On coarser axes of an anisotropic grid the
    // surface sits up to (H - h) / 2 off the midpoint; diagonal steps err the same way as for any
    // centre-to-centre EDT, within half a voxel of the true surface.
    const double halfVoxel = 0.5 * std::min({spacing.x, spacing.y, spacing.z});
    const double band = bandMm;
    DistanceField field;
    field.grid = mask.grid;
    field.bandMm = bandMm;
    field.distanceMm.resize(count);
    for (std::size_t v = 0; v < count; ++v) {
        const double d = mask.inside[v] ? -(std::sqrt(double(toOutside[v])) - halfVoxel)
                                        : std::sqrt(double(toInside[v])) - halfVoxel;
        field.distanceMm[v] = float(std::clamp(d, -band, band));
    }
    return field;
}

} // namespace volclip::segmentation
