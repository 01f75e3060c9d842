// Mesh import (STL, OBJ, PLY, OFF through OpenMesh): the input's last byte picks the format,
// as io::readMesh goes by the file name.

#include "FuzzInput.h"

#include "volclip/core/Error.h"
#include "volclip/io/Mesh.h"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace volclip;
    const fuzz::ChosenInput input = fuzz::splitVariant(data, size, fuzz::kMeshFiles.size());
    const auto path = fuzz::writeScratchFile(fuzz::kMeshFiles[input.variant], input.file);
    try {
        const io::Mesh mesh = io::readMesh(path);
        for (const glm::uvec3& triangle : mesh.triangles)
            VOLCLIP_CHECK(triangle.x < mesh.positions.size() &&
                          triangle.y < mesh.positions.size() && triangle.z < mesh.positions.size());
    } catch (const Error& error) {
        // Bad input is normal: only crashes, sanitizer reports, hangs and runaway memory count.
        fuzz::refused(error);
    }
    return 0;
}
