#pragma once

// Opening data in the viewer (drag and drop, the Data panel's file browser): what a file is, by
// its content, and the scene spec that opening some files makes of the one shown. No GL and no
// window: the viewer runs this on its worker thread, and tests call it directly.

#include "volclip/io/RawImage.h"
#include "volclip/scene/SceneSpec.h"

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace volclip::app {

/// What a file or folder opens as (docs/viewer.md, "Opening data", states the rule).
enum class DataKind {
    Volume,   ///< replaces the volume: a new scene
    LabelMap, ///< the labels; added to those open when there are some
    Mesh,     ///< a clip object
    Preset,   ///< a whole scene
    Dicom,    ///< a DICOM folder (or a DICOMDIR or DICOM file in it): listed, then a series opens
};
const char* dataKindName(DataKind kind); ///< "volume", "label map", ...

/// A file to open and what it opens as.
struct DataFile {
    DataFile() = default;
    DataFile(std::filesystem::path p, DataKind k, std::string s = {})
        : path(std::move(p)), kind(k), series(std::move(s))
    {
    }
    std::filesystem::path path; ///< of Dicom: the folder to scan
    DataKind kind = DataKind::Volume;
    std::string series; ///< of a volume in a DICOM folder: the series (SceneSpec::series)
};

/// Whether an image is a label map rather than an intensity volume: integer voxels, none
/// negative or above 65535, and piecewise constant, i.e. at least half of the non-zero voxels
/// equal their neighbour along x. Atlases and segmentations are regions of one value (0.7 to
/// 0.93 of their voxels do, AAL, JHU, Harvard-Oxford, Brodmann, AICHA); MR is noisy and
/// smooth (0.09 to 0.23 for Colin27 and its brain-extracted versions, 8-bit as they are).
bool looksLikeLabelMap(const io::RawImage& image);

/// What `path` opens as, by the rule: a folder, a DICOMDIR or a DICOM file is DICOM (the
/// folder it is in); .json a preset; .stl/.obj/.ply/.off a mesh; a Slicer .seg.nrrd, an image
/// with a label table beside it, or one that looksLikeLabelMap, a label map; another image a
/// volume. Reads the image to decide. Throws Error "PATH: problem" for a file that is missing,
/// unreadable or of no kind the viewer opens.
DataFile classifyData(const std::filesystem::path& path);

/// The spec that opening `files` (classified) makes of `shown`, the spec on screen. A volume
/// starts a new scene (the same render size and background, no labels, clip objects, tags or
/// fading of the old volume); label maps become the labels, or are added to them; meshes are
/// added as clip objects; a preset replaces the spec before the other files apply. A DICOM
/// folder must have been resolved to a volume (a series chosen) before. Throws Error when the
/// files do not make one scene: several volumes or presets at once.
scene::SceneSpec specWithData(const scene::SceneSpec& shown, const std::vector<DataFile>& files);

/// The files opened last, newest first (at most `kRecentFiles`), kept in
/// $XDG_CONFIG_HOME/volclip/recent.txt (~/.config/volclip when unset), one path per line.
constexpr std::size_t kRecentFiles = 12;
std::filesystem::path recentFilesPath();
std::vector<std::filesystem::path> readRecentFiles();
/// Put `paths` first in the list and write it (atomically); a list that cannot be written is a
/// warning on stderr, not an error: opening the data succeeded.
std::vector<std::filesystem::path>
rememberRecentFiles(const std::vector<std::filesystem::path>& paths);

} // namespace volclip::app
