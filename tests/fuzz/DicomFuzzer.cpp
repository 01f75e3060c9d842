// DICOM: what `volclip info FILE` and a folder scan do with one file, through volclip's own
// parser: io::scanDicomSeries of the file (its header read), then, of a file that lists as one
// volume, io::readImage (the pixel data read or decoded) and its thumbnail; and the same bytes as
// the DICOMDIR of a folder. GDCM's JPEG and JPEG-LS codecs and OpenJPEG run on what passes the
// header checks; they are not instrumented, and a crash in them is a crash of this harness: the
// reader must refuse, before a codec runs, what would make one fail.

#include "FuzzInput.h"

#include "volclip/io/DicomSeries.h"
#include "volclip/core/Error.h"
#include "volclip/io/RawImage.h"
#include "volclip/io/ReadLimits.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace volclip;
    // An input of a few KB may still claim (and, compressed, decode to) a large image; the
    // harness allows 64 MiB of decoded pixels, well under libFuzzer's 512 MB allocation limit.
    static const bool limited = [] {
        io::ReadLimits limits = io::readLimits();
        limits.maxDecodedBytes = std::uint64_t(64) << 20;
        io::setReadLimits(limits);
        return true;
    }();
    (void)limited;
    const std::span<const std::uint8_t> bytes(data, size);
    const std::filesystem::path path = fuzz::writeScratchFile("input.dcm", bytes);
    try {
        const io::DicomScan scan = io::scanDicomSeries(path);
        // One file given: its one series, or an Error.
        VOLCLIP_CHECK(scan.series.size() == 1);
        VOLCLIP_CHECK(scan.unreadable.empty());
        const io::DicomSeries& series = scan.series.front();
        VOLCLIP_CHECK(series.slices == 1 && series.columns >= 0 && series.rows >= 0);
        try {
            io::dicomThumbnail(series, 16);
        } catch (const Error& error) {
            fuzz::refused(error);
        }
        if (series.notVolume.empty()) {
            const io::RawImage raw = io::readImage(path);
            VOLCLIP_CHECK(raw.grid.dims.x == series.columns && raw.grid.dims.y == series.rows &&
                          raw.grid.dims.z == 1);
            VOLCLIP_CHECK(raw.bytes.size() == raw.grid.voxelCount() * io::scalarTypeSize(raw.type));
        }
    } catch (const Error& error) {
        // Bad input is normal: only crashes, sanitizer reports, hangs and runaway memory count.
        fuzz::refused(error);
    }
    // The same bytes as a folder's DICOMDIR: its records, and the files they name (none there).
    static const std::filesystem::path folder = [] {
        std::filesystem::path made = fuzz::scratchFolder() / "cd";
        std::filesystem::create_directories(made);
        return made;
    }();
    fuzz::writeScratchFile("cd/DICOMDIR", bytes);
    try {
        io::scanDicomSeries(folder);
    } catch (const Error& error) {
        fuzz::refused(error);
    }
    return 0;
}
