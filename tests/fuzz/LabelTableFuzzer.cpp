// Label tables: the input's last byte picks a names file (.txt: mricron, FreeSurfer, Slicer,
// ITK-SNAP) or a colour table (.lut: binary or text), as io::readLabelTable goes by the name.

#include "FuzzInput.h"

#include "volclip/core/Error.h"
#include "volclip/io/LabelTable.h"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace volclip;
    const fuzz::ChosenInput input = fuzz::splitVariant(data, size, fuzz::kLabelTableFiles.size());
    const auto path = fuzz::writeScratchFile(fuzz::kLabelTableFiles[input.variant], input.file);
    try {
        io::readLabelTable(path);
    } catch (const Error& error) {
        // Bad input is normal: only crashes, sanitizer reports, hangs and runaway memory count.
        fuzz::refused(error);
    }
    return 0;
}
