#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace volclip::io {

struct LabelEntry {
    std::string name;
    glm::u8vec3 colour{200, 200, 200};
    bool hasColour = false;
};

/// Names and colours of label IDs.
struct LabelTable {
    std::map<std::uint16_t, LabelEntry> entries;
};

/// The colour of a label its table gives none (0..1): hues a golden-angle step apart, so
/// neighbouring IDs differ clearly, never darker than 0.35. Tags and the viewer's label
/// overlay both use it, so a label looks the same in 3D and on the slices.
glm::vec3 paletteColour(std::uint16_t id);

/// Read a label table: mricron names (.txt: "ID Name [group]" lines), FreeSurfer (*LUT.txt) and
/// 3D Slicer (.ctbl) colour tables ("ID Name R G B A"), ITK-SNAP label descriptions
/// (IDX R G B A VIS MSH "LABEL"), a BIDS segmentation table (.tsv: a header naming `index`,
/// `name` and optionally `color` #RRGGBB, tab-separated), or a mricron colour lookup table
/// (.lut: binary 768 bytes, 256 R then 256 G then 256 B; or text "ID R G B"). Throws Error naming
/// the file on bad input, including an ID listed twice.
LabelTable readLabelTable(const std::filesystem::path& path);

/// The label table that sits beside a label map (aal.nii.gz -> aal.nii.txt names merged with
/// aal.nii.lut colours; then aal.txt/aal.lut; then BIDS's aal.tsv; then 3D Slicer colour tables
/// aal.nii.ctbl, aal.ctbl, aal_ColorTable.ctbl), if any. For a 3D Slicer segmentation (.seg.nrrd):
/// the segments' names and colours from its header. For a FreeSurfer label map (.mgz, .mgh,
/// .mgh.gz) with no table beside it: freeSurferColourLut() when there is one.
std::optional<LabelTable> findLabelTableBeside(const std::filesystem::path& labelMapPath);

/// $FREESURFER_HOME/FreeSurferColorLUT.txt when FREESURFER_HOME is set and the file exists.
std::optional<std::filesystem::path> freeSurferColourLut();

/// The files findLabelTableBeside reads for `labelMapPath` (none for a .seg.nrrd, which holds
/// its own table; nor freeSurferColourLut(), which is not beside it): what a command must not
/// overwrite while it reads them.
std::vector<std::filesystem::path> labelTableFilesBeside(const std::filesystem::path& labelMapPath);

/// Write a 3D Slicer colour table (.ctbl: "ID Name R G B A" lines, spaces in names as
/// underscores), atomically; readLabelTable reads it back. Throws Error when it cannot be written.
void writeColourTable(const LabelTable& table, const std::filesystem::path& path);

} // namespace volclip::io
