// NIfTI-1 and NIfTI-2 (single .nii/.nii.gz files and .hdr/.img pairs), either byte order.

#include "ReaderSupport.h"

#include "volclip/core/Message.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <system_error>

namespace fs = std::filesystem;

namespace volclip::io::detail {

namespace {

constexpr std::int32_t kNifti1HeaderSize = 348;
constexpr std::int32_t kNifti2HeaderSize = 540;

std::int32_t byteSwapped(std::int32_t value)
{
    const auto u = std::uint32_t(value);
    return std::int32_t((u >> 24) | ((u >> 8) & 0xff00u) | ((u << 8) & 0xff0000u) | (u << 24));
}

/// Fields of the header in file byte order, read at their offsets.
class HeaderBytes {
public:
    HeaderBytes(const std::vector<std::uint8_t>& bytes, bool swapped)
        : bytes_(bytes), swapped_(swapped)
    {
    }

    template <typename T>
    T at(std::size_t offset) const
    {
        std::uint8_t raw[sizeof(T)];
        std::memcpy(raw, bytes_.data() + offset, sizeof(T));
        if (swapped_) std::reverse(raw, raw + sizeof(T));
        return loadScalar<T>(raw);
    }

    std::string text(std::size_t offset, std::size_t length) const
    {
        std::string value(reinterpret_cast<const char*>(bytes_.data() + offset), length);
        return value.substr(0, value.find('\0'));
    }

private:
    const std::vector<std::uint8_t>& bytes_;
    bool swapped_;
};

/// The header fields volclip uses, the same for both versions.
struct NiftiHeader {
    int version = 1;
    bool singleFile = true;
    bool analyze = false;
    std::array<std::int64_t, 8> dim{};
    int datatype = 0;
    std::array<double, 8> pixdim{};
    double voxOffset = 0.0;
    double sclSlope = 0.0;
    double sclInter = 0.0;
    int qformCode = 0;
    int sformCode = 0;
    double quaternB = 0.0, quaternC = 0.0, quaternD = 0.0;
    glm::dvec3 qoffset{0.0};
    std::array<std::array<double, 4>, 3> srow{};
};

const char* datatypeName(int datatype)
{
    switch (datatype) {
    case 0: return "unknown";
    case 1: return "binary";
    case 2: return "uint8";
    case 4: return "int16";
    case 8: return "int32";
    case 16: return "float32";
    case 32: return "complex64";
    case 64: return "float64";
    case 128: return "rgb24";
    case 256: return "int8";
    case 512: return "uint16";
    case 768: return "uint32";
    case 1024: return "int64";
    case 1280: return "uint64";
    case 1536: return "float128";
    case 1792: return "complex128";
    case 2048: return "complex256";
    case 2304: return "rgba32";
    default: return "not a NIfTI datatype";
    }
}

std::optional<ScalarType> scalarTypeOf(int datatype)
{
    switch (datatype) {
    case 2: return ScalarType::UInt8;
    case 4: return ScalarType::Int16;
    case 8: return ScalarType::Int32;
    case 16: return ScalarType::Float32;
    case 64: return ScalarType::Float64;
    case 256: return ScalarType::Int8;
    case 512: return ScalarType::UInt16;
    case 768: return ScalarType::UInt32;
    default: return std::nullopt;
    }
}

NiftiHeader parseNifti1(const fs::path& path, const HeaderBytes& h)
{
    NiftiHeader header;
    header.version = 1;
    const std::string magic = h.text(344, 4);
    if (magic == "n+1") {
        header.singleFile = true;
    } else if (magic == "ni1") {
        header.singleFile = false;
    } else if (lowerExtension(path).rfind(".hdr", 0) == 0) {
        // An Analyze 7.5 header: same layout for what we need, but no transforms.
        header.singleFile = false;
        header.analyze = true;
    } else {
        fail(path, "not a NIfTI file (bad magic in a 348-byte header)");
    }
    for (int i = 0; i < 8; ++i) header.dim[i] = h.at<std::int16_t>(40 + 2 * i);
    header.datatype = h.at<std::int16_t>(70);
    for (int i = 0; i < 8; ++i) header.pixdim[i] = h.at<float>(76 + 4 * i);
    header.voxOffset = h.at<float>(108);
    header.sclSlope = h.at<float>(112);
    header.sclInter = h.at<float>(116);
    if (!header.analyze) {
        header.qformCode = h.at<std::int16_t>(252);
        header.sformCode = h.at<std::int16_t>(254);
        header.quaternB = h.at<float>(256);
        header.quaternC = h.at<float>(260);
        header.quaternD = h.at<float>(264);
        header.qoffset = {h.at<float>(268), h.at<float>(272), h.at<float>(276)};
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c) header.srow[r][c] = h.at<float>(280 + 16 * r + 4 * c);
    }
    return header;
}

NiftiHeader parseNifti2(const fs::path& path, const HeaderBytes& h)
{
    NiftiHeader header;
    header.version = 2;
    const std::string magic = h.text(4, 4);
    if (magic == "n+2") {
        header.singleFile = true;
    } else if (magic == "ni2") {
        header.singleFile = false;
    } else {
        fail(path, "not a NIfTI file (bad magic in a 540-byte header)");
    }
    // The four bytes after the magic catch files mangled by text-mode transfers.
    static constexpr std::uint8_t kSignature[4] = {'\r', '\n', 0x1a, '\n'};
    for (int i = 0; i < 4; ++i) {
        if (h.at<std::uint8_t>(8 + std::size_t(i)) != kSignature[i])
            fail(path, "damaged NIfTI-2 magic (file transferred in text mode?)");
    }
    header.datatype = h.at<std::int16_t>(12);
    for (int i = 0; i < 8; ++i) header.dim[i] = h.at<std::int64_t>(16 + 8 * std::size_t(i));
    for (int i = 0; i < 8; ++i) header.pixdim[i] = h.at<double>(104 + 8 * std::size_t(i));
    header.voxOffset = double(h.at<std::int64_t>(168));
    header.sclSlope = h.at<double>(176);
    header.sclInter = h.at<double>(184);
    header.qformCode = h.at<std::int32_t>(344);
    header.sformCode = h.at<std::int32_t>(348);
    header.quaternB = h.at<double>(352);
    header.quaternC = h.at<double>(360);
    header.quaternD = h.at<double>(368);
    header.qoffset = {h.at<double>(376), h.at<double>(384), h.at<double>(392)};
    for (std::size_t r = 0; r < 3; ++r)
        for (std::size_t c = 0; c < 4; ++c) header.srow[r][c] = h.at<double>(400 + 32 * r + 8 * c);
    return header;
}

bool isUsableTransform(const glm::dmat4& m)
{
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (!std::isfinite(m[c][r])) return false;
    return std::abs(glm::determinant(glm::dmat3(m))) > 1e-12;
}

std::optional<glm::dmat4> sformTransform(const NiftiHeader& header)
{
    glm::dmat4 m(1.0);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) m[c][r] = header.srow[std::size_t(r)][std::size_t(c)];
    if (!isUsableTransform(m)) return std::nullopt;
    return m;
}

/// The quaternion form of the NIfTI-1 standard (nifti1.h, "METHOD 2").
std::optional<glm::dmat4> qformTransform(const fs::path& path, const NiftiHeader& header)
{
    double b = header.quaternB, c = header.quaternC, d = header.quaternD;
    if (!std::isfinite(b) || !std::isfinite(c) || !std::isfinite(d)) return std::nullopt;
    double a = 1.0 - (b * b + c * c + d * d);
    if (a < 1e-7) {
        // Rounding pushed (b, c, d) past unit length: a 180-degree rotation, renormalised.
        const double norm = std::sqrt(b * b + c * c + d * d);
        b /= norm;
        c /= norm;
        d /= norm;
        a = 0.0;
    } else {
        a = std::sqrt(a);
    }
    glm::dvec3 size;
    for (int i = 0; i < 3; ++i) {
        const double dx = std::abs(header.pixdim[std::size_t(i) + 1]);
        if (!std::isfinite(dx) || dx == 0.0) {
            fail(path, "invalid voxel size pixdim[" + std::to_string(i + 1) + "] = " +
                           std::to_string(header.pixdim[std::size_t(i) + 1]) + " for the qform");
        }
        size[i] = dx;
    }
    const double qfac = header.pixdim[0] < 0.0 ? -1.0 : 1.0;
    const glm::dmat3 rotation(
        // Columns of R (glm is column-major).
        glm::dvec3(a * a + b * b - c * c - d * d, 2 * (b * c + a * d), 2 * (b * d - a * c)),
        glm::dvec3(2 * (b * c - a * d), a * a + c * c - b * b - d * d, 2 * (c * d + a * b)),
        glm::dvec3(2 * (b * d + a * c), 2 * (c * d - a * b), a * a + d * d - c * c - b * b));
    glm::dmat4 m(1.0);
    m[0] = glm::dvec4(rotation[0] * size.x, 0.0);
    m[1] = glm::dvec4(rotation[1] * size.y, 0.0);
    m[2] = glm::dvec4(rotation[2] * (size.z * qfac), 0.0);
    m[3] = glm::dvec4(header.qoffset, 1.0);
    if (!isUsableTransform(m)) return std::nullopt;
    return m;
}

glm::dmat4 pixdimTransform(const fs::path& path, const NiftiHeader& header)
{
    glm::dmat4 m(1.0);
    for (int i = 0; i < 3; ++i) {
        const double dx = header.pixdim[std::size_t(i) + 1];
        if (!std::isfinite(dx) || dx <= 0.0) {
            fail(path, "invalid voxel size pixdim = " + std::to_string(header.pixdim[1]) + " " +
                           std::to_string(header.pixdim[2]) + " " +
                           std::to_string(header.pixdim[3]) + " (each must be positive)");
        }
        m[i][i] = dx;
    }
    return m;
}

fs::path pairedImageFile(const fs::path& headerPath)
{
    fs::path base = headerPath;
    if (toLower(base.extension().string()) == ".gz") base = base.parent_path() / base.stem();
    base.replace_extension();
    for (const char* extension : {".img", ".IMG", ".img.gz", ".IMG.gz"}) {
        fs::path candidate = base;
        candidate += extension;
        std::error_code error;
        // A symlink beside the header that points elsewhere (/etc/passwd) is refused before
        // anything follows it.
        if (fs::symlink_status(candidate, error).type() == fs::file_type::not_found) continue;
        candidate = dataFileInside(headerPath, candidate.filename(), "image file");
        if (fs::is_regular_file(candidate, error)) return candidate;
    }
    fail(headerPath, "image file " + base.filename().string() + ".img not found beside the header");
}

} // namespace

RawImage readNifti(const fs::path& path, int frame)
{
    const Compression compression = hasGzipMagic(path) ? Compression::Deflate : Compression::None;
    FileInput input(path, 0, compression);
    std::vector<std::uint8_t> bytes(4);
    if (input.read(bytes.data(), 4) < 4) fail(path, "not a NIfTI file (too short)");

    std::int32_t sizeofHdr = loadScalar<std::int32_t>(bytes.data());
    bool swapped = false;
    if (byteSwapped(sizeofHdr) == kNifti1HeaderSize ||
        byteSwapped(sizeofHdr) == kNifti2HeaderSize) {
        swapped = true;
        sizeofHdr = byteSwapped(sizeofHdr);
    }
    if (sizeofHdr != kNifti1HeaderSize && sizeofHdr != kNifti2HeaderSize) {
        fail(path, "not a NIfTI file (sizeof_hdr is " + std::to_string(sizeofHdr) +
                       ", expected 348 or 540)");
    }
    bytes.resize(std::size_t(sizeofHdr));
    input.readExactly(bytes.data() + 4, bytes.size() - 4, "NIfTI header");
    const HeaderBytes fields(bytes, swapped);
    const NiftiHeader header =
        sizeofHdr == kNifti1HeaderSize ? parseNifti1(path, fields) : parseNifti2(path, fields);

    const std::int64_t rank = header.dim[0];
    if (rank < 1 || rank > 7)
        fail(path, "invalid number of dimensions dim[0] = " + std::to_string(rank));
    std::array<std::int64_t, 3> dims{1, 1, 1};
    for (int i = 0; i < 3; ++i)
        if (i + 1 <= rank) dims[std::size_t(i)] = header.dim[std::size_t(i) + 1];
    const std::uint64_t voxels = checkedVoxelCount(path, dims);
    const std::int64_t frames = rank >= 4 ? header.dim[4] : 1;
    if (frames < 1 || frames > std::numeric_limits<int>::max())
        fail(path, "invalid number of frames dim[4] = " + std::to_string(frames));
    if (frame >= frames)
        fail(path,
             "frame " + std::to_string(frame) + " asked for, the file has " +
                 std::to_string(frames) +
                 (frames == 1 ? " frame" : " frames (0 to " + std::to_string(frames - 1) + ")"));

    const auto type = scalarTypeOf(header.datatype);
    if (!type) {
        fail(path, "unsupported datatype " + std::to_string(header.datatype) + " (" +
                       datatypeName(header.datatype) + ")");
    }

    RawImage raw;
    raw.format = header.version == 1 ? ImageFormat::Nifti1 : ImageFormat::Nifti2;
    raw.type = *type;
    raw.frames = int(frames);
    raw.frame = frame;
    raw.grid.dims = glm::ivec3(int(dims[0]), int(dims[1]), int(dims[2]));
    if (std::isfinite(header.sclSlope) && header.sclSlope != 0.0) {
        raw.slope = header.sclSlope;
        raw.intercept = std::isfinite(header.sclInter) ? header.sclInter : 0.0;
    }

    std::optional<glm::dmat4> transform;
    // A transform the header says it has but that is not finite or not invertible gives way to
    // the next one (sform, qform, pixdim), with a warning naming the file.
    std::string unusable;
    if (header.sformCode > 0 && (transform = sformTransform(header))) {
        raw.geometrySource = "sform";
    } else if (header.sformCode > 0) {
        unusable = "sform (sform_code " + std::to_string(header.sformCode) + ")";
    }
    if (!transform && header.qformCode > 0 && (transform = qformTransform(path, header))) {
        raw.geometrySource = "qform";
    } else if (!transform && header.qformCode > 0) {
        unusable += (unusable.empty() ? "" : " and its ") + std::string("qform (qform_code ") +
                    std::to_string(header.qformCode) + ")";
    }
    if (!unusable.empty())
        warn(path.string() + ": the header's " + unusable +
             " is not finite or not invertible; using the " +
             (transform ? raw.geometrySource : std::string("voxel sizes (pixdim)")) + " instead");
    if (!transform) {
        transform = pixdimTransform(path, header);
        raw.geometrySource = "pixdim";
    }
    raw.grid.worldFromVoxel = *transform;

    const double voxOffset = header.voxOffset;
    if (!std::isfinite(voxOffset) || voxOffset < 0.0 || voxOffset > 1e12 ||
        voxOffset != std::floor(voxOffset))
        fail(path, "invalid vox_offset " + std::to_string(voxOffset));
    const std::uint64_t dataBytes = voxels * scalarTypeSize(raw.type);
    // The frames one after another, each a whole 3D volume (a frame's voxels fit in memory, so
    // this product does not overflow: frames < 2^31, dataBytes < 2^35).
    const std::uint64_t frameOffset = std::uint64_t(frame) * dataBytes;
    if (header.singleFile) {
        if (voxOffset < double(sizeofHdr)) {
            fail(path, "invalid vox_offset " + std::to_string(voxOffset) + " (inside the header)");
        }
        input.skip(std::uint64_t(voxOffset) - std::uint64_t(sizeofHdr), "header extensions");
        if (frameOffset > 0)
            input.skip(frameOffset, "frames before frame " + std::to_string(frame));
        raw.bytes = readVoxelBytes(input, dataBytes, path);
    } else {
        const fs::path imagePath = pairedImageFile(path);
        const Compression imageCompression =
            hasGzipMagic(imagePath) ? Compression::Deflate : Compression::None;
        // Inflated data cannot be seeked into: skip the offset by reading through it.
        const std::uint64_t start = std::uint64_t(voxOffset) + frameOffset;
        FileInput image(imagePath, imageCompression == Compression::None ? start : 0,
                        imageCompression);
        if (imageCompression == Compression::Deflate) image.skip(start, "offset");
        raw.bytes = readVoxelBytes(image, dataBytes, imagePath);
    }
    if (swapped) swapBytes(raw.bytes, scalarTypeSize(raw.type));
    return raw;
}

} // namespace volclip::io::detail
