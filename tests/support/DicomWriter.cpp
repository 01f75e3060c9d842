#include "DicomWriter.h"
#include "DicomElements.h"

#include <gdcmDataElement.h>
#include <gdcmDataSet.h>
#include <gdcmFile.h>
#include <gdcmTransferSyntax.h>
#include <gdcmWriter.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <numeric>

namespace volclip::test {

void putDicomElement(gdcm::DataSet& dataSet, std::uint16_t group, std::uint16_t element,
                     gdcm::VR vr, std::string value)
{
    if (value.size() % 2) value.push_back(vr == gdcm::VR::UI ? '\0' : ' ');
    gdcm::DataElement data(gdcm::Tag(group, element));
    data.SetVR(vr);
    data.SetByteValue(value.data(), std::uint32_t(value.size()));
    dataSet.Replace(data);
}

namespace {

void putUnsignedShort(gdcm::DataSet& dataSet, std::uint16_t group, std::uint16_t element,
                      std::uint16_t value)
{
    gdcm::DataElement data(gdcm::Tag(group, element));
    data.SetVR(gdcm::VR::US);
    data.SetByteValue(reinterpret_cast<const char*>(&value), 2);
    dataSet.Replace(data);
}

std::string decimals(std::initializer_list<double> values)
{
    std::string text;
    for (double v : values) text += (text.empty() ? "" : "\\") + decimalString(v);
    return text;
}

} // namespace

std::string decimalString(double value)
{
    char text[64];
    for (int digits = 15; digits > 1; --digits) {
        std::snprintf(text, sizeof text, "%.*g", digits, value);
        if (std::string(text).size() <= 16) return text;
    }
    return text;
}

std::vector<std::filesystem::path> writeDicomSeries(const std::filesystem::path& folder,
                                                    const DicomSeriesSpec& spec,
                                                    const std::string& prefix)
{
    const glm::ivec3 dims = spec.dims;
    const std::size_t sliceVoxels = std::size_t(dims.x) * std::size_t(dims.y);
    EXPECT_EQ(spec.stored.size(), sliceVoxels * std::size_t(dims.z));
    std::vector<int> fileOfSlice = spec.fileOfSlice;
    if (fileOfSlice.empty()) {
        fileOfSlice.resize(std::size_t(dims.z));
        std::iota(fileOfSlice.begin(), fileOfSlice.end(), 0);
    }
    // DICOM patient coordinates are LPS: x and y of RAS negated.
    const glm::dmat4 lpsFromRas(glm::dvec4(-1, 0, 0, 0), glm::dvec4(0, -1, 0, 0),
                                glm::dvec4(0, 0, 1, 0), glm::dvec4(0, 0, 0, 1));
    const glm::dmat4 lpsFromVoxel = lpsFromRas * spec.worldFromVoxel;
    const glm::dvec3 columnStep(lpsFromVoxel[0]), rowStep(lpsFromVoxel[1]);
    const glm::dvec3 rowCosine = glm::normalize(columnStep), columnCosine = glm::normalize(rowStep);

    std::vector<std::filesystem::path> files;
    for (int k = 0; k < dims.z; ++k) {
        gdcm::Writer writer;
        gdcm::File& file = writer.GetFile();
        file.GetHeader().SetDataSetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
        gdcm::DataSet& ds = file.GetDataSet();
        const int number = fileOfSlice[std::size_t(k)];
        putDicomElement(ds, 0x0008, 0x0016, gdcm::VR::UI,
                        spec.modality == "CT" ? "1.2.840.10008.5.1.4.1.1.2"
                                              : "1.2.840.10008.5.1.4.1.1.4");
        putDicomElement(ds, 0x0008, 0x0018, gdcm::VR::UI,
                        spec.seriesUid + ".9." + std::to_string(number + 1));
        putDicomElement(ds, 0x0008, 0x0060, gdcm::VR::CS, spec.modality);
        putDicomElement(ds, 0x0008, 0x103e, gdcm::VR::LO, spec.description);
        putDicomElement(ds, 0x0010, 0x0010, gdcm::VR::PN, "Test^Phantom");
        putDicomElement(ds, 0x0020, 0x000d, gdcm::VR::UI, "1.2.826.0.1.3680043.9.7433.2");
        putDicomElement(ds, 0x0020, 0x000e, gdcm::VR::UI, spec.seriesUid);
        putDicomElement(ds, 0x0020, 0x0011, gdcm::VR::IS, std::to_string(spec.seriesNumber));
        putDicomElement(ds, 0x0020, 0x0013, gdcm::VR::IS, std::to_string(number + 1));
        const glm::dvec3 position(lpsFromVoxel * glm::dvec4(0.0, 0.0, double(k), 1.0));
        putDicomElement(ds, 0x0020, 0x0032, gdcm::VR::DS,
                        decimals({position.x, position.y, position.z}));
        putDicomElement(ds, 0x0020, 0x0037, gdcm::VR::DS,
                        decimals({rowCosine.x, rowCosine.y, rowCosine.z, columnCosine.x,
                                  columnCosine.y, columnCosine.z}));
        // PixelSpacing: between rows (along a column) first.
        putDicomElement(ds, 0x0028, 0x0030, gdcm::VR::DS,
                        decimals({glm::length(rowStep), glm::length(columnStep)}));
        putDicomElement(ds, 0x0018, 0x0050, gdcm::VR::DS,
                        decimalString(glm::length(glm::dvec3(lpsFromVoxel[2]))));
        putUnsignedShort(ds, 0x0028, 0x0002, 1);
        putDicomElement(ds, 0x0028, 0x0004, gdcm::VR::CS, "MONOCHROME2");
        putUnsignedShort(ds, 0x0028, 0x0010, std::uint16_t(dims.y));
        putUnsignedShort(ds, 0x0028, 0x0011, std::uint16_t(dims.x));
        putUnsignedShort(ds, 0x0028, 0x0100, 16);
        putUnsignedShort(ds, 0x0028, 0x0101, 16);
        putUnsignedShort(ds, 0x0028, 0x0102, 15);
        putUnsignedShort(ds, 0x0028, 0x0103, 1);
        const std::size_t which = spec.slopes.size() == 1 ? 0 : std::size_t(k);
        putDicomElement(
            ds, 0x0028, 0x1052, gdcm::VR::DS,
            decimalString(spec.intercepts[spec.intercepts.size() == 1 ? 0 : std::size_t(k)]));
        putDicomElement(ds, 0x0028, 0x1053, gdcm::VR::DS, decimalString(spec.slopes[which]));
        gdcm::DataElement pixels(gdcm::Tag(0x7fe0, 0x0010));
        pixels.SetVR(gdcm::VR::OW);
        pixels.SetByteValue(
            reinterpret_cast<const char*>(spec.stored.data() + std::size_t(k) * sliceVoxels),
            std::uint32_t(sliceVoxels * sizeof(std::int16_t)));
        ds.Replace(pixels);

        char name[32];
        std::snprintf(name, sizeof name, "%03d.dcm", number);
        const std::filesystem::path path = folder / (prefix + name);
        writer.SetFileName(path.c_str());
        EXPECT_TRUE(writer.Write()) << path;
        files.push_back(path);
    }
    return files;
}

} // namespace volclip::test
