// MetaImage (ITK's format): .mha with the data after the header, .mhd with a separate file.

#include "ReaderSupport.h"

#include <glm/glm.hpp>

#include <cmath>
#include <map>
#include <optional>
#include <system_error>

namespace fs = std::filesystem;

namespace volclip::io::detail {

namespace {

std::optional<ScalarType> metaScalarType(const std::string& name)
{
    static const std::map<std::string, ScalarType> kTypes = {
        {"MET_CHAR", ScalarType::Int8},     {"MET_UCHAR", ScalarType::UInt8},
        {"MET_SHORT", ScalarType::Int16},   {"MET_USHORT", ScalarType::UInt16},
        {"MET_INT", ScalarType::Int32},     {"MET_UINT", ScalarType::UInt32},
        {"MET_FLOAT", ScalarType::Float32}, {"MET_DOUBLE", ScalarType::Float64},
    };
    const auto found = kTypes.find(name);
    if (found == kTypes.end()) return std::nullopt;
    return found->second;
}

bool parseBool(const fs::path& path, const std::string& key, const std::string& value)
{
    const std::string v = toLower(value);
    if (v == "true" || v == "1" || v == "yes") return true;
    if (v == "false" || v == "0" || v == "no") return false;
    fail(path, "invalid " + key + " '" + value + "' (expected True or False)");
}

} // namespace

RawImage readMetaImage(const fs::path& path)
{
    const TextHeader header = readTextHeader(path, false, "elementdatafile");
    std::map<std::string, std::string> fields;
    for (std::size_t n = 0; n < header.lines.size(); ++n) {
        const std::string line = trim(header.lines[n]);
        if (line.empty() || line.front() == '#') continue;
        const std::size_t equals = line.find('=');
        if (equals == std::string::npos) {
            if (n == 0) fail(path, "not a MetaImage file (expected 'Key = Value' lines)");
            fail(path, "line " + std::to_string(n + 1) + ": expected 'Key = Value'");
        }
        fields[toLower(trim(line.substr(0, equals)))] = trim(line.substr(equals + 1));
    }
    const auto field = [&](std::initializer_list<const char*> names) -> std::optional<std::string> {
        for (const char* name : names) {
            const auto found = fields.find(name);
            if (found != fields.end()) return found->second;
        }
        return std::nullopt;
    };
    const auto required = [&](const char* key, const char* name) {
        const auto value = field({key});
        if (!value) fail(path, std::string("not a MetaImage file (missing ") + name + ")");
        return *value;
    };

    if (const auto objectType = field({"objecttype"});
        objectType && toLower(*objectType) != "image")
        fail(path, "unsupported ObjectType '" + *objectType + "' (expected Image)");
    const std::int64_t nDims = parseInteger(path, "NDims", required("ndims", "NDims"));
    const std::string typeName = required("elementtype", "ElementType");
    const std::string dataFile = required("elementdatafile", "ElementDataFile");
    if (nDims != 3)
        fail(path, "only 3D images are supported (NDims = " + std::to_string(nDims) + ")");
    const auto type = metaScalarType(typeName);
    if (!type) {
        fail(path, "unsupported ElementType '" + typeName +
                       "' (supported: MET_UCHAR, MET_CHAR, MET_SHORT, MET_USHORT, MET_INT, "
                       "MET_UINT, MET_FLOAT, MET_DOUBLE)");
    }
    if (const auto channels = field({"elementnumberofchannels"});
        channels && parseInteger(path, "ElementNumberOfChannels", *channels) != 1)
        fail(path,
             "only scalar images are supported (ElementNumberOfChannels = " + *channels + ")");
    if (const auto binary = field({"binarydata"});
        binary && !parseBool(path, "BinaryData", *binary))
        fail(path, "ASCII MetaImage data (BinaryData = False) is not supported");

    const std::vector<double> dimSize =
        parseNumbers(path, "DimSize", required("dimsize", "DimSize"));
    if (dimSize.size() != 3) fail(path, "DimSize must have 3 values");
    std::array<std::int64_t, 3> dims{};
    for (int i = 0; i < 3; ++i) {
        const double d = dimSize[std::size_t(i)];
        if (d != std::floor(d) || std::abs(d) > 1e18) fail(path, "invalid DimSize");
        dims[std::size_t(i)] = std::int64_t(d);
    }
    const std::uint64_t voxels = checkedVoxelCount(path, dims);

    RawImage raw;
    raw.format = ImageFormat::MetaImage;
    raw.type = *type;
    raw.grid.dims = glm::ivec3(int(dims[0]), int(dims[1]), int(dims[2]));

    const auto vector3 = [&](const std::string& key, const std::string& text) {
        const std::vector<double> v = parseNumbers(path, key, text);
        if (v.size() != 3) fail(path, key + " must have 3 values");
        for (double x : v)
            if (!std::isfinite(x)) fail(path, key + " has a value that is not a finite number");
        return glm::dvec3(v[0], v[1], v[2]);
    };
    glm::dvec3 spacing{1.0};
    if (const auto text = field({"elementspacing"})) spacing = vector3("ElementSpacing", *text);
    glm::dvec3 origin{0.0};
    if (const auto text = field({"offset", "position", "origin"}))
        origin = vector3("Offset", *text);
    glm::dmat3 direction(1.0);
    const auto matrixText = field({"transformmatrix", "orientation", "rotation"});
    if (matrixText) {
        const std::vector<double> v = parseNumbers(path, "TransformMatrix", *matrixText);
        if (v.size() != 9) fail(path, "TransformMatrix must have 9 values");
        // ITK reads the values in groups of three, each the direction of one index axis.
        for (int axis = 0; axis < 3; ++axis)
            for (int r = 0; r < 3; ++r) direction[axis][r] = v[std::size_t(3 * axis + r)];
    }
    glm::dmat4 lps(1.0);
    for (int axis = 0; axis < 3; ++axis)
        lps[axis] = glm::dvec4(direction[axis] * spacing[axis], 0.0);
    lps[3] = glm::dvec4(origin, 1.0);
    // MetaImage coordinates are LPS, as everywhere in ITK.
    glm::dmat4 m = lps;
    for (int c = 0; c < 4; ++c) {
        m[c][0] = -m[c][0];
        m[c][1] = -m[c][1];
    }
    if (std::abs(glm::determinant(glm::dmat3(m))) < 1e-12 ||
        !std::isfinite(glm::determinant(glm::dmat3(m))))
        fail(path, "degenerate geometry (ElementSpacing or TransformMatrix)");
    raw.grid.worldFromVoxel = m;
    raw.geometrySource = matrixText ? "TransformMatrix" : "ElementSpacing";

    bool bigEndian = false;
    if (const auto msb = field({"binarydatabyteordermsb", "elementbyteordermsb"}))
        bigEndian = parseBool(path, "BinaryDataByteOrderMSB", *msb);
    bool compressed = false;
    if (const auto text = field({"compresseddata"}))
        compressed = parseBool(path, "CompressedData", *text);

    fs::path dataPath = path;
    std::uint64_t offset = header.dataOffset;
    if (toLower(dataFile) != "local") {
        if (toLower(dataFile).rfind("list", 0) == 0 || dataFile.find('%') != std::string::npos)
            fail(path, "multi-file data (ElementDataFile = " + dataFile + ") is not supported");
        dataPath = dataFileInside(path, dataFile, "ElementDataFile");
        offset = 0;
        requireRegularFile(dataPath);
    }
    const std::uint64_t dataBytes = voxels * scalarTypeSize(raw.type);
    if (const auto text = field({"headersize"})) {
        const std::int64_t skip = parseInteger(path, "HeaderSize", *text);
        if (skip == -1 && !compressed) {
            // -1: the data are the last bytes of the file.
            std::error_code error;
            const std::uint64_t size = fs::file_size(dataPath, error);
            if (error || size < dataBytes) {
                fail(dataPath, "truncated: expected " + std::to_string(dataBytes) +
                                   " bytes of voxel data, got " + std::to_string(error ? 0 : size));
            }
            offset = size - dataBytes;
        } else if (skip >= 0) {
            offset += std::uint64_t(skip);
        } else {
            fail(path, "invalid HeaderSize " + *text);
        }
    }
    FileInput input(dataPath, offset, compressed ? Compression::Deflate : Compression::None);
    raw.bytes = readVoxelBytes(input, dataBytes, dataPath);
    if (bigEndian != (std::endian::native == std::endian::big))
        swapBytes(raw.bytes, scalarTypeSize(raw.type));
    return raw;
}

} // namespace volclip::io::detail
