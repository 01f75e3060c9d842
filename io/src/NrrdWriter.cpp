// NRRD writer (teem's format), the counterpart of NrrdReader.cpp.

#include "volclip/io/ImageWriter.h"

#include "ReaderSupport.h"

#include "volclip/io/AtomicFile.h"
#include "volclip/core/Error.h"
#include "volclip/io/NiftiWriter.h"

#include <glm/glm.hpp>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <system_error>

namespace fs = std::filesystem;

namespace volclip::io {

namespace {

const char* nrrdTypeName(ScalarType type)
{
    switch (type) {
    case ScalarType::UInt8: return "unsigned char";
    case ScalarType::Int8: return "signed char";
    case ScalarType::UInt16: return "unsigned short";
    case ScalarType::Int16: return "short";
    case ScalarType::UInt32: return "unsigned int";
    case ScalarType::Int32: return "int";
    case ScalarType::Float32: return "float";
    case ScalarType::Float64: return "double";
    }
    return "unsigned char";
}

/// The shortest text that reads back as the same double.
std::string exactNumber(double value)
{
    if (value == 0.0) value = 0.0; // no "-0"
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    return std::string(buffer, result.ptr);
}

std::string vectorText(const glm::dvec3& v)
{
    std::string text = "(";
    text += exactNumber(v.x);
    text += ',';
    text += exactNumber(v.y);
    text += ',';
    text += exactNumber(v.z);
    text += ')';
    return text;
}

/// Key and value of a `key:=value` line cannot hold a line break or, in the key, ":=".
std::string oneLine(std::string text)
{
    for (char& c : text)
        if (c == '\n' || c == '\r') c = ' ';
    return text;
}

void writeBytes(const fs::path& target, const fs::path& temporary, const std::string& header,
                const std::vector<std::uint8_t>& data, bool gzip)
{
    // Text header in plain bytes; the data after it (attached) raw or as one gzip member.
    std::FILE* file = std::fopen(temporary.c_str(), "wb");
    if (!file) throw Error(target.string() + ": cannot write: " + std::strerror(errno));
    bool written = std::fwrite(header.data(), 1, header.size(), file) == header.size();
    if (written && !data.empty()) {
        if (!gzip) {
            written = std::fwrite(data.data(), 1, data.size(), file) == data.size();
        } else {
            z_stream stream{};
            written = deflateInit2(&stream, 6, Z_DEFLATED, 31, 8, Z_DEFAULT_STRATEGY) == Z_OK;
            std::vector<std::uint8_t> out(1 << 16);
            std::size_t done = 0;
            int status = Z_OK;
            while (written && status != Z_STREAM_END) {
                if (stream.avail_in == 0 && done < data.size()) {
                    const std::size_t chunk = std::min<std::size_t>(data.size() - done, 1u << 30);
                    stream.next_in = const_cast<Bytef*>(data.data() + done);
                    stream.avail_in = uInt(chunk);
                    done += chunk;
                }
                stream.next_out = out.data();
                stream.avail_out = uInt(out.size());
                status = deflate(&stream, done == data.size() ? Z_FINISH : Z_NO_FLUSH);
                if (status == Z_STREAM_ERROR) written = false;
                const std::size_t produced = out.size() - stream.avail_out;
                if (written && std::fwrite(out.data(), 1, produced, file) != produced)
                    written = false;
            }
            deflateEnd(&stream);
        }
    }
    const int error = errno;
    if (std::fclose(file) != 0 || !written)
        throw Error(target.string() + ": cannot write: " + std::strerror(written ? errno : error));
}

bool endsWith(const std::string& text, const std::string& end)
{
    return text.size() >= end.size() &&
           text.compare(text.size() - end.size(), end.size(), end) == 0;
}

} // namespace

void writeNrrd(const RawImage& image, const fs::path& path, const NrrdWriteOptions& options)
{
    VOLCLIP_CHECK(image.bytes.size() == image.grid.voxelCount() * scalarTypeSize(image.type));
    VOLCLIP_CHECK(image.slope == 1.0 && image.intercept == 0.0);
    const std::string extension = detail::lowerExtension(path);
    if (extension != ".nrrd" && extension != ".nhdr")
        throw Error(path.string() + ": cannot write: a NRRD file ends in .nrrd or .nhdr");
    const glm::dmat4& m = image.grid.worldFromVoxel;
    if (std::abs(glm::determinant(glm::dmat3(m))) < 1e-12)
        throw Error(path.string() + ": cannot write: degenerate worldFromVoxel");

    // RAS (the project's world) to LPS: negate x and y.
    const glm::dvec3 lps(-1.0, -1.0, 1.0);
    std::string header = "NRRD0004\n"
                         "# Complete NRRD file format specification at:\n"
                         "# http://teem.sourceforge.net/nrrd/format.html\n";
    header += std::string("type: ") + nrrdTypeName(image.type) + "\n";
    header += "dimension: 3\nspace: left-posterior-superior\n";
    header += "sizes: " + std::to_string(image.grid.dims.x) + " " +
              std::to_string(image.grid.dims.y) + " " + std::to_string(image.grid.dims.z) + "\n";
    header += "space directions: " + vectorText(glm::dvec3(m[0]) * lps) + " " +
              vectorText(glm::dvec3(m[1]) * lps) + " " + vectorText(glm::dvec3(m[2]) * lps) + "\n";
    header += "kinds: domain domain domain\n";
    if (scalarTypeSize(image.type) > 1) header += "endian: little\n";
    header += std::string("encoding: ") + (options.gzip ? "gzip" : "raw") + "\n";
    header += "space origin: " + vectorText(glm::dvec3(m[3]) * lps) + "\n";

    std::vector<std::uint8_t> data = image.bytes;
    if constexpr (std::endian::native == std::endian::big)
        detail::swapBytes(data, scalarTypeSize(image.type));

    if (extension == ".nrrd") {
        for (const auto& [key, value] : options.keyValues)
            header += oneLine(key) + ":=" + oneLine(value) + "\n";
        header += "\n";
        writeAtomically(path, [&](const fs::path& temporary) {
            writeBytes(path, temporary, header, data, options.gzip);
        });
        return;
    }
    const fs::path dataPath = imageFilesWritten(path, options.gzip).back();
    header += "data file: " + dataPath.filename().string() + "\n";
    for (const auto& [key, value] : options.keyValues)
        header += oneLine(key) + ":=" + oneLine(value) + "\n";
    // Both to temporaries, then renamed data first: an existing pair is never left with one
    // file replaced and the other not, and a data file without its header is never left behind.
    writeAtomicallyTogether({dataPath, path}, [&](const std::vector<fs::path>& temporaries) {
        writeBytes(dataPath, temporaries[0], "", data, options.gzip);
        writeBytes(path, temporaries[1], header, {}, false);
    });
}

std::vector<fs::path> imageFilesWritten(const fs::path& path, bool gzip)
{
    const std::string name = path.filename().string();
    if (detail::lowerExtension(path) != ".nhdr") return {path};
    const std::string stem = name.substr(0, name.size() - 5);
    return {path, path.parent_path() / (stem + (gzip ? ".raw.gz" : ".raw"))};
}

void writeImage(const RawImage& image, const fs::path& path)
{
    const std::string name = detail::toLower(path.filename().string());
    if (endsWith(name, ".nii") || endsWith(name, ".nii.gz")) return writeNifti(image, path);
    if (endsWith(name, ".nrrd") || endsWith(name, ".nhdr")) return writeNrrd(image, path);
    if (endsWith(name, ".mgz") || endsWith(name, ".mgh") || endsWith(name, ".mgh.gz"))
        return writeMgh(image, path);
    throw Error(path.string() + ": cannot write: unknown image extension (expected .nii, "
                                ".nii.gz, .nrrd, .nhdr, .mgz or .mgh)");
}

} // namespace volclip::io
