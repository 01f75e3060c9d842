#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace volclip::io {

/// What a reader may do with a file it did not write: how much decoded voxel data it may
/// allocate, and whether a header may name data outside its own folder. Like Pillow's
/// MAX_IMAGE_PIXELS and libpng's user limits, the defaults refuse what a small hostile file could
/// ask for; a user raises them for data that needs it (--max-memory, VOLCLIP_MAX_MEMORY,
/// volclip.set_max_memory(); --allow-outside-data, allow_outside_data=True).
struct ReadLimits {
    /// Largest decoded image (voxel data as stored, of the frame read; of a DICOM series, all
    /// its slices; of a surface, its vertex and triangle arrays) a reader allocates. Checked from
    /// the header before anything is allocated or inflated.
    std::uint64_t maxDecodedBytes = kDefaultMaxDecodedBytes;
    /// Whether a detached data file (NRRD `data file`, MetaImage `ElementDataFile`, an Analyze
    /// `.img`, a GIfTI `ExternalFileName`) or a file a DICOMDIR names may lie, after symlinks,
    /// outside the folder of the header that names it; and whether a folder scan follows
    /// symlinks out of the scanned folder.
    bool allowOutsideData = false;

    /// 1 GiB: a 512x512x2048 int16 CT.
    static constexpr std::uint64_t kDefaultMaxDecodedBytes = std::uint64_t(1) << 30;
};

/// The limits in force on this thread: a ScopedReadLimits of this thread if there is one, else
/// the process's (setReadLimits; at start the defaults, with maxDecodedBytes from the
/// environment variable VOLCLIP_MAX_MEMORY when it is set and valid).
ReadLimits readLimits();
/// Set the process's limits (the command line's flags, volclip.set_max_memory()).
void setReadLimits(const ReadLimits& limits);

/// Limits for the reads this thread makes while it lives (a Python call's allow_outside_data),
/// then the ones before. Work a reader hands to other threads takes the limits with it.
class ScopedReadLimits {
public:
    explicit ScopedReadLimits(const ReadLimits& limits);
    ~ScopedReadLimits();
    ScopedReadLimits(const ScopedReadLimits&) = delete;
    ScopedReadLimits& operator=(const ScopedReadLimits&) = delete;

private:
    std::optional<ReadLimits> previous_;
};

/// A memory size as people write it: "1073741824", "512M", "1.5G", "2GiB", "800 MB" (K, M, G, T
/// are powers of 1024, with or without "B"/"iB"). nullopt when it is not one, or not positive.
std::optional<std::uint64_t> parseMemorySize(std::string_view text);
/// A byte count as messages show it: "1.0 GiB", "512.0 MiB", "700 bytes".
std::string memorySizeText(std::uint64_t bytes);

/// The environment variable that sets the process's maxDecodedBytes at start.
inline constexpr const char* kMaxMemoryVariable = "VOLCLIP_MAX_MEMORY";
/// An Error naming VOLCLIP_MAX_MEMORY when it is set to something parseMemorySize does not
/// take (the command line checks it at start; otherwise the default is used).
void checkMaxMemoryVariable();

} // namespace volclip::io
