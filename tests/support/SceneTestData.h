#pragma once

#include "TestData.h"

#include "volclip/io/NiftiWriter.h"
#include "volclip/io/Phantom.h"

#include <cstring>
#include <filesystem>
#include <fstream>

namespace volclip::test {

/// The 48^3 phantom as files in `folder`: phantom.nii.gz, labels.nii.gz and the label table
/// labels.nii.txt beside it (labels 1 .. 9, 8 and 9 the hippocampi).
struct PhantomFiles {
    std::filesystem::path volume;
    std::filesystem::path labels;
};

/// 16-bit voxels on `grid` as an image to write.
inline io::RawImage rawOf(const io::Grid& grid, const std::vector<std::uint16_t>& values)
{
    io::RawImage raw;
    raw.grid = grid;
    raw.type = io::ScalarType::UInt16;
    raw.bytes.resize(values.size() * 2);
    std::memcpy(raw.bytes.data(), values.data(), raw.bytes.size());
    return raw;
}

/// A label map written as NIfTI.
inline void writeLabelMapFile(const io::LabelMap& labels, const std::filesystem::path& file)
{
    io::writeNifti(rawOf(labels.grid, labels.labels), file);
}

inline PhantomFiles writePhantomFiles(const std::filesystem::path& folder)
{
    const io::Phantom phantom = io::makePhantom(48);
    PhantomFiles files{folder / "phantom.nii.gz", folder / "labels.nii.gz"};
    io::RawImage volume = rawOf(phantom.volume.grid, phantom.volume.stored);
    volume.slope = phantom.volume.scale;
    volume.intercept = phantom.volume.offset;
    io::writeNifti(volume, files.volume);
    io::writeNifti(rawOf(phantom.labels.grid, phantom.labels.labels), files.labels);
    std::ofstream table(folder / "labels.nii.txt");
    for (const auto& [id, entry] : phantom.table.entries) table << id << " " << entry.name << "\n";
    return files;
}

} // namespace volclip::test
