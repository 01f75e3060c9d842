#pragma once

// What every harness shares: the readers take file paths, so each input becomes a file in a
// folder of the fuzzing process's own.

#include <array>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

namespace volclip::fuzz {

/// A folder of this process's own (the pid in its name, so parallel fuzzers never share one):
/// on /dev/shm when there is one, as a harness writes thousands of files a second, else in the
/// temporary folder. Made on first use, removed when the process exits normally.
const std::filesystem::path& scratchFolder();

/// Called with the message of each input a reader refuses: prints it when VOLCLIP_FUZZ_VERBOSE
/// is set (to see why a seed is refused), else nothing, as refusing bad input is normal.
void refused(const std::exception& error);

/// Write `bytes` to `scratchFolder() / name`, replacing what was there, and return the path.
std::filesystem::path writeScratchFile(std::string_view name, std::span<const std::uint8_t> bytes);

/// An input whose last byte chooses one of `variants` (the file name extension of a reader that
/// goes by it); the bytes before it are the file. The seeds end with their variant's index.
struct ChosenInput {
    std::span<const std::uint8_t> file;
    std::size_t variant = 0;
};
ChosenInput splitVariant(const std::uint8_t* data, std::size_t size, std::size_t variants);

/// The files the variant byte chooses between, shared by the harnesses and the seeds.
inline constexpr std::array<std::string_view, 4> kMeshFiles = {"input.stl", "input.obj",
                                                               "input.ply", "input.off"};
inline constexpr std::array<std::string_view, 2> kLabelTableFiles = {"input.txt", "input.lut"};

} // namespace volclip::fuzz
