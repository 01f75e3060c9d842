#include "volclip/segmentation/Shape.h"

#include "volclip/core/Error.h"
#include "volclip/core/Text.h"

#include <cstdio>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <string_view>
#include <vector>

namespace volclip::segmentation {

namespace {

constexpr std::string_view kSphereForm = "sphere:CX,CY,CZ,R";
constexpr std::string_view kBoxForm = "box:X0,Y0,Z0,X1,Y1,Z1";
constexpr std::string_view kCylinderForm = "cylinder:CX,CY,CZ,R,AXIS";

/// The whole field must be one finite number: "1.5x" or "" is rejected, not read as 1.5 or 0.
bool parseNumber(std::string_view field, double& value)
{
    const char* first = field.data();
    const char* last = field.data() + field.size();
    if (first != last && *first == '+') {
        ++first; // from_chars takes no leading '+'; "+-1" stays malformed
        if (first != last && *first == '-') return false;
    }
    const auto [end, ec] = std::from_chars(first, last, value);
    return first != last && ec == std::errc{} && end == last && std::isfinite(value);
}

[[noreturn]] void fail(const std::string& flag, const std::string& text, std::string_view why)
{
    throw Error(flag + " " + text + ": " + std::string(why));
}

std::vector<double> parseNumbers(const std::vector<std::string>& fields, std::size_t count,
                                 const std::string& flag, const std::string& text,
                                 std::string_view form)
{
    if (fields.size() != count) fail(flag, text, "expected " + std::string(form));
    std::vector<double> values(count);
    for (std::size_t i = 0; i < count; ++i) {
        if (!parseNumber(fields[i], values[i])) fail(flag, text, "expected " + std::string(form));
    }
    return values;
}

/// Signed distance of a capped cylinder from its radial and axial offsets: the 2D box SDF in the
/// (radius, axis) half-plane, exact because the cylinder is a solid of revolution.
double cappedCylinderDistance(double radialMm, double axialMm, double radiusMm, double halfLengthMm)
{
    const double dr = radialMm - radiusMm;
    const double da = std::abs(axialMm) - halfLengthMm;
    const double outside = std::hypot(std::max(dr, 0.0), std::max(da, 0.0));
    return outside + std::min(std::max(dr, da), 0.0);
}

/// A frame (u, v, w) with w along `axis`, right-handed so that CCW around w is CCW seen from +w.
void axisFrame(int axis, glm::dvec3& u, glm::dvec3& v, glm::dvec3& w)
{
    w = glm::dvec3(0.0);
    w[axis] = 1.0;
    u = glm::dvec3(0.0);
    u[(axis + 1) % 3] = 1.0;
    v = glm::cross(w, u);
}

io::Mesh sphereMesh(const glm::dvec3& centre, double radius, int segments)
{
    // A UV sphere: `segments` around, segments / 2 latitude bands, one vertex at each pole, so
    // the quads near the equator are close to square and no vertex is duplicated at the seam.
    const int around = std::max(segments, 3);
    const int bands = std::max(around / 2, 2);
    io::Mesh mesh;
    auto vertexAt = [&](double theta, double phi) {
        const glm::dvec3 dir{std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                             std::cos(theta)};
        mesh.positions.emplace_back(centre + radius * dir);
    };
    vertexAt(0.0, 0.0); // north pole, index 0
    for (int ring = 1; ring < bands; ++ring) {
        const double theta = std::numbers::pi * ring / bands;
        for (int s = 0; s < around; ++s) vertexAt(theta, 2.0 * std::numbers::pi * s / around);
    }
    const unsigned south = unsigned(mesh.positions.size());
    vertexAt(std::numbers::pi, 0.0);

    auto ringVertex = [&](int ring, int s) {
        return unsigned(1 + (ring - 1) * around + (s % around));
    };
    // Outward means CCW seen from outside: with theta growing southward and phi eastward,
    // (north, west, east) order follows from d/dtheta x d/dphi pointing out.
    for (int s = 0; s < around; ++s) {
        mesh.triangles.emplace_back(0u, ringVertex(1, s), ringVertex(1, s + 1));
    }
    for (int ring = 1; ring + 1 < bands; ++ring) {
        for (int s = 0; s < around; ++s) {
            const unsigned a = ringVertex(ring, s), b = ringVertex(ring, s + 1);
            const unsigned c = ringVertex(ring + 1, s), d = ringVertex(ring + 1, s + 1);
            mesh.triangles.emplace_back(a, c, d);
            mesh.triangles.emplace_back(a, d, b);
        }
    }
    for (int s = 0; s < around; ++s) {
        mesh.triangles.emplace_back(south, ringVertex(bands - 1, s + 1), ringVertex(bands - 1, s));
    }
    return mesh;
}

io::Mesh boxMesh(const glm::dvec3& lo, const glm::dvec3& hi)
{
    io::Mesh mesh;
    for (int corner = 0; corner < 8; ++corner) {
        mesh.positions.emplace_back((corner & 1) ? hi.x : lo.x, (corner & 2) ? hi.y : lo.y,
                                    (corner & 4) ? hi.z : lo.z);
    }
    // Each face as a quad CCW seen from outside (corner bit 0 = x, bit 1 = y, bit 2 = z).
    const unsigned faces[6][4] = {
        {0, 4, 6, 2}, // -x
        {1, 3, 7, 5}, // +x
        {0, 1, 5, 4}, // -y
        {2, 6, 7, 3}, // +y
        {0, 2, 3, 1}, // -z
        {4, 5, 7, 6}, // +z
    };
    for (const auto& f : faces) {
        mesh.triangles.emplace_back(f[0], f[1], f[2]);
        mesh.triangles.emplace_back(f[0], f[2], f[3]);
    }
    return mesh;
}

io::Mesh cylinderMesh(const glm::dvec3& centre, double radius, double halfLength, int axis,
                      int segments)
{
    const int around = std::max(segments, 3);
    glm::dvec3 u, v, w;
    axisFrame(axis, u, v, w);
    io::Mesh mesh;
    for (int cap = 0; cap < 2; ++cap) {
        const double h = cap == 0 ? -halfLength : halfLength;
        for (int s = 0; s < around; ++s) {
            const double phi = 2.0 * std::numbers::pi * s / around;
            mesh.positions.emplace_back(centre + radius * (std::cos(phi) * u + std::sin(phi) * v) +
                                        h * w);
        }
    }
    const unsigned bottomCentre = unsigned(mesh.positions.size());
    mesh.positions.emplace_back(centre - halfLength * w);
    const unsigned topCentre = unsigned(mesh.positions.size());
    mesh.positions.emplace_back(centre + halfLength * w);

    auto bottom = [&](int s) { return unsigned(s % around); };
    auto top = [&](int s) { return unsigned(around + s % around); };
    for (int s = 0; s < around; ++s) {
        mesh.triangles.emplace_back(bottom(s), bottom(s + 1), top(s + 1));
        mesh.triangles.emplace_back(bottom(s), top(s + 1), top(s));
        mesh.triangles.emplace_back(topCentre, top(s), top(s + 1));
        mesh.triangles.emplace_back(bottomCentre, bottom(s + 1), bottom(s));
    }
    return mesh;
}

} // namespace

std::string Shape::text() const
{
    std::string out;
    const auto add = [&out](double value) {
        char buffer[32];
        std::snprintf(buffer, sizeof buffer, "%.9g", value);
        if (out.back() != ':') out += ',';
        out += buffer;
    };
    switch (kind) {
    case Kind::Sphere:
        out = "sphere:";
        for (double v : {centre.x, centre.y, centre.z, radiusMm}) add(v);
        break;
    case Kind::Box:
        out = "box:";
        for (double v : {boxMin.x, boxMin.y, boxMin.z, boxMax.x, boxMax.y, boxMax.z}) add(v);
        break;
    case Kind::Cylinder:
        out = "cylinder:";
        for (double v : {centre.x, centre.y, centre.z, radiusMm}) add(v);
        out += std::string(",") + "xyz"[axis];
        break;
    }
    return out;
}

Shape Shape::parse(const std::string& text, const std::string& flag)
{
    const std::size_t colon = text.find(':');
    const std::string_view kind = std::string_view(text).substr(0, colon);
    const std::string_view rest =
        colon == std::string::npos ? std::string_view{} : std::string_view(text).substr(colon + 1);
    const std::vector<std::string> fields = splitAt(rest, ',');

    Shape shape;
    if (kind == "sphere") {
        const auto values = parseNumbers(fields, 4, flag, text, kSphereForm);
        shape.kind = Kind::Sphere;
        shape.centre = {values[0], values[1], values[2]};
        shape.radiusMm = values[3];
        if (!(shape.radiusMm > 0.0)) fail(flag, text, "radius must be > 0");
    } else if (kind == "box") {
        const auto values = parseNumbers(fields, 6, flag, text, kBoxForm);
        shape.kind = Kind::Box;
        shape.boxMin = {values[0], values[1], values[2]};
        shape.boxMax = {values[3], values[4], values[5]};
        if (!glm::all(glm::lessThan(shape.boxMin, shape.boxMax))) {
            fail(flag, text, "box min must be < max on every axis");
        }
    } else if (kind == "cylinder") {
        if (fields.size() != 5) fail(flag, text, "expected " + std::string(kCylinderForm));
        const std::vector<std::string> numbers(fields.begin(), fields.begin() + 4);
        const auto values = parseNumbers(numbers, 4, flag, text, kCylinderForm);
        shape.kind = Kind::Cylinder;
        shape.centre = {values[0], values[1], values[2]};
        shape.radiusMm = values[3];
        if (!(shape.radiusMm > 0.0)) fail(flag, text, "radius must be > 0");
        const std::string& axis = fields[4];
        if (axis == "x") {
            shape.axis = 0;
        } else if (axis == "y") {
            shape.axis = 1;
        } else if (axis == "z") {
            shape.axis = 2;
        } else {
            fail(flag, text, "cylinder axis must be x, y or z");
        }
    } else {
        fail(flag, text,
             "expected " + std::string(kSphereForm) + ", " + std::string(kBoxForm) + " or " +
                 std::string(kCylinderForm));
    }
    return shape;
}

double Shape::signedDistanceMm(const glm::dvec3& world) const
{
    switch (kind) {
    case Kind::Sphere: return glm::length(world - centre) - radiusMm;
    case Kind::Box: {
        // Outside: length of the offset past the faces; inside: minus the nearest face distance.
        const glm::dvec3 half = 0.5 * (boxMax - boxMin);
        const glm::dvec3 q = glm::abs(world - 0.5 * (boxMin + boxMax)) - half;
        const double outside = glm::length(glm::max(q, glm::dvec3(0.0)));
        return outside + std::min(std::max({q.x, q.y, q.z}), 0.0);
    }
    case Kind::Cylinder: {
        glm::dvec3 offset = world - centre;
        const double axial = offset[axis];
        offset[axis] = 0.0;
        return cappedCylinderDistance(glm::length(offset), axial, radiusMm, halfLengthMm);
    }
    }
    return 0.0;
}

io::Mesh Shape::mesh(int segments) const
{
    switch (kind) {
    case Kind::Sphere: return sphereMesh(centre, radiusMm, segments);
    case Kind::Box: return boxMesh(boxMin, boxMax);
    case Kind::Cylinder: return cylinderMesh(centre, radiusMm, halfLengthMm, axis, segments);
    }
    return {};
}

DistanceField distanceFromShape(const Shape& shape, const io::Grid& grid, float bandMm)
{
    DistanceField field;
    field.grid = grid;
    field.bandMm = bandMm;
    field.distanceMm.resize(grid.voxelCount());
    const glm::dvec3 origin(grid.worldFromVoxel[3]);
    const glm::dvec3 stepI(grid.worldFromVoxel[0]), stepJ(grid.worldFromVoxel[1]),
        stepK(grid.worldFromVoxel[2]);
    const double band = bandMm;
    for (int k = 0; k < grid.dims.z; ++k) {
        for (int j = 0; j < grid.dims.y; ++j) {
            const glm::dvec3 rowStart = origin + double(j) * stepJ + double(k) * stepK;
            std::size_t index = grid.index(0, j, k);
            for (int i = 0; i < grid.dims.x; ++i, ++index) {
                const double d = shape.signedDistanceMm(rowStart + double(i) * stepI);
                field.distanceMm[index] = float(std::clamp(d, -band, band));
            }
        }
    }
    return field;
}

} // namespace volclip::segmentation
