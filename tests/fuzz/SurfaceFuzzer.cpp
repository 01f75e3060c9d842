// FreeSurfer triangle surfaces (io::readMesh recognises them by their magic bytes, whatever the
// name): the counts, the faces' vertex numbers and the volume-info footer.

#include "FuzzInput.h"

#include "volclip/core/Error.h"
#include "volclip/io/Mesh.h"

#include <cmath>
#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace volclip;
    const auto path = fuzz::writeScratchFile("lh.pial", {data, size});
    try {
        io::MeshReadOptions options;
        options.surfaceCentreRas = glm::dvec3(1.0, -2.0, 3.0);
        const io::Mesh mesh = io::readMesh(path, options);
        for (const glm::uvec3& triangle : mesh.triangles)
            VOLCLIP_CHECK(triangle.x < mesh.positions.size() &&
                          triangle.y < mesh.positions.size() && triangle.z < mesh.positions.size());
        for (const glm::vec3& p : mesh.positions)
            VOLCLIP_CHECK(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
    } catch (const Error& error) {
        // Bad input is normal: only crashes, sanitizer reports, hangs and runaway memory count.
        fuzz::refused(error);
    }
    return 0;
}
