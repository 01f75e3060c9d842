#pragma once

// Writing single DICOM elements with GDCM, for tests that build files themselves.

#include <gdcmDataSet.h>
#include <gdcmVR.h>

#include <cstdint>
#include <string>

namespace volclip::test {

/// Set element (group, element) of `dataSet` to the bytes of `value` with `vr`, padded to an even
/// length as DICOM asks (UI with a NUL, the others with a space).
void putDicomElement(gdcm::DataSet& dataSet, std::uint16_t group, std::uint16_t element,
                     gdcm::VR vr, std::string value);

} // namespace volclip::test
