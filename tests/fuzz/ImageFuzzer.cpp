// The image readers (NIfTI, NRRD, MetaImage): io::readImage picks the reader by the file name,
// which VOLCLIP_FUZZ_HEADER_FILE gives (one fuzzer per format), then the conversions every
// caller makes, to a volume and to a label map.

#include "FuzzInput.h"

#include "volclip/core/Error.h"
#include "volclip/io/LabelMap.h"
#include "volclip/io/RawImage.h"
#include "volclip/io/SlicerSegmentation.h"
#include "volclip/io/Volume.h"

#include <cstddef>
#include <cstdint>

#ifndef VOLCLIP_FUZZ_HEADER_FILE
#error "VOLCLIP_FUZZ_HEADER_FILE names the input file, e.g. \"input.nrrd\""
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace volclip;
    const std::span<const std::uint8_t> bytes(data, size);
    const auto path = fuzz::writeScratchFile(VOLCLIP_FUZZ_HEADER_FILE, bytes);
    // Detached headers read their voxels from a second file (NIfTI input.hdr from input.img,
    // the seeds' NRRD and MetaImage headers name input.raw): the same bytes stand in for it.
    fuzz::writeScratchFile("input.img", bytes);
    fuzz::writeScratchFile("input.raw", bytes);
    try {
        const io::RawImage raw = io::readImage(path);
        VOLCLIP_CHECK(raw.grid.dims.x > 0 && raw.grid.dims.y > 0 && raw.grid.dims.z > 0);
        VOLCLIP_CHECK(raw.bytes.size() == raw.grid.voxelCount() * io::scalarTypeSize(raw.type));
        try {
            const io::Volume volume = io::volumeFromRaw(raw, path.string());
            VOLCLIP_CHECK(volume.stored.size() == raw.grid.voxelCount());
        } catch (const Error& error) {
            fuzz::refused(error);
        }
        try {
            const io::LabelMap labels = io::labelMapFromRaw(raw, path.string());
            VOLCLIP_CHECK(labels.labels.size() == raw.grid.voxelCount());
        } catch (const Error& error) {
            fuzz::refused(error);
        }
    } catch (const Error& error) {
        // Bad input is normal: only crashes, sanitizer reports, hangs and runaway memory count.
        fuzz::refused(error);
    }
    // NRRD with 3D Slicer's segment keys: label maps read it through its own reader.
    try {
        if (io::isSlicerSegmentation(path)) {
            const io::SlicerSegmentation segmentation = io::readSlicerSegmentation(path);
            VOLCLIP_CHECK(segmentation.labels.labels.size() ==
                          segmentation.labels.grid.voxelCount());
            VOLCLIP_CHECK(!segmentation.table().entries.empty());
        }
    } catch (const Error& error) {
        fuzz::refused(error);
    }
    return 0;
}
