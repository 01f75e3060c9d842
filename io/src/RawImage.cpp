#include "volclip/io/RawImage.h"

#include "ReaderSupport.h"

#include "volclip/core/Error.h"

namespace fs = std::filesystem;

namespace volclip::io {

const char* scalarTypeName(ScalarType type)
{
    switch (type) {
    case ScalarType::UInt8: return "uint8";
    case ScalarType::Int8: return "int8";
    case ScalarType::UInt16: return "uint16";
    case ScalarType::Int16: return "int16";
    case ScalarType::UInt32: return "uint32";
    case ScalarType::Int32: return "int32";
    case ScalarType::Float32: return "float32";
    case ScalarType::Float64: return "float64";
    }
    return "unknown";
}

std::size_t scalarTypeSize(ScalarType type)
{
    switch (type) {
    case ScalarType::UInt8:
    case ScalarType::Int8: return 1;
    case ScalarType::UInt16:
    case ScalarType::Int16: return 2;
    case ScalarType::UInt32:
    case ScalarType::Int32:
    case ScalarType::Float32: return 4;
    case ScalarType::Float64: return 8;
    }
    return 1;
}

bool isIntegerType(ScalarType type)
{
    return type != ScalarType::Float32 && type != ScalarType::Float64;
}

const char* imageFormatName(ImageFormat format)
{
    switch (format) {
    case ImageFormat::Nifti1: return "NIfTI-1";
    case ImageFormat::Nifti2: return "NIfTI-2";
    case ImageFormat::Nrrd: return "NRRD";
    case ImageFormat::MetaImage: return "MetaImage";
    case ImageFormat::Dicom: return "DICOM";
    case ImageFormat::Mgh: return "MGH";
    }
    return "unknown";
}

double RawImage::storedValue(std::size_t index) const
{
    VOLCLIP_CHECK((index + 1) * scalarTypeSize(type) <= bytes.size());
    const std::uint8_t* at = bytes.data() + index * scalarTypeSize(type);
    using detail::loadScalar;
    switch (type) {
    case ScalarType::UInt8: return loadScalar<std::uint8_t>(at);
    case ScalarType::Int8: return loadScalar<std::int8_t>(at);
    case ScalarType::UInt16: return loadScalar<std::uint16_t>(at);
    case ScalarType::Int16: return loadScalar<std::int16_t>(at);
    case ScalarType::UInt32: return loadScalar<std::uint32_t>(at);
    case ScalarType::Int32: return loadScalar<std::int32_t>(at);
    case ScalarType::Float32: return loadScalar<float>(at);
    case ScalarType::Float64: return loadScalar<double>(at);
    }
    return 0.0;
}

RawImage readImage(const fs::path& path, int frame)
{
    return readImage(path, ImageReadOptions{frame, {}});
}

RawImage readImage(const fs::path& path, const ImageReadOptions& options)
{
    const int frame = options.frame;
    if (frame < 0)
        detail::fail(path, "frame " + std::to_string(frame) + " asked for (frames count from 0)");
    // DICOM first: a folder is a series, and a DICOM file may have any name but that of another
    // format (isDicomPath).
    if (isDicomPath(path)) {
        if (frame > 0)
            detail::fail(path, "frame " + std::to_string(frame) +
                                   " asked for, DICOM images here have 1 frame");
        return detail::readDicom(path, options.series);
    }
    detail::requireRegularFile(path);
    if (!options.series.empty())
        detail::fail(path, "series " + options.series +
                               " asked for, but this is not a DICOM folder or file");
    const std::string extension = detail::lowerExtension(path);
    const auto singleFrame = [&](RawImage raw) {
        // NRRD and MetaImage volumes here are 3D (their readers refuse more axes).
        if (frame > 0)
            detail::fail(path,
                         "frame " + std::to_string(frame) + " asked for, the file has 1 frame");
        return raw;
    };
    if (extension == ".nii" || extension == ".nii.gz" || extension == ".hdr" ||
        extension == ".hdr.gz")
        return detail::readNifti(path, frame);
    if (extension == ".mgh" || extension == ".mgz" || extension == ".mgh.gz")
        return detail::readMgh(path, frame);
    if (extension == ".nrrd" || extension == ".nhdr") return singleFrame(detail::readNrrd(path));
    if (extension == ".mha" || extension == ".mhd") return singleFrame(detail::readMetaImage(path));
    detail::fail(path,
                 "unsupported file type " +
                     (extension.empty() ? std::string("(no extension)") : "'" + extension + "'") +
                     " (supported: .nii, .nii.gz, .hdr/.img, .nrrd, .nhdr, .mha, .mhd, .mgh, .mgz, "
                     "DICOM .dcm files and folders)");
}

} // namespace volclip::io
