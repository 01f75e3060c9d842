#pragma once

// DICOM files written byte by byte (PS3.5 §7, PS3.10 §7.1) for the tests of volclip's own
// parser: encodings, sequences and encapsulated pixel data laid out exactly as a test wants,
// including the damaged layouts no DICOM writer produces.

#include "IoTestUtil.h"

#include <zlib.h>

#include <cstdint>
#include <string>
#include <vector>

namespace volclip::test {

/// The elements of a data set in one encoding, appended in the order the test gives them.
class DicomDataSet {
public:
    explicit DicomDataSet(bool explicitVr = true, bool bigEndian = false)
        : mExplicit(explicitVr), mBig(bigEndian)
    {
    }

    /// An element with `vr` (ignored in implicit VR) and `value` as it is, padded to even length.
    DicomDataSet& element(std::uint16_t group, std::uint16_t element, const std::string& vr,
                          Bytes value)
    {
        if (value.size() % 2) value.push_back(vr == "UI" ? 0 : (vr == "OB" ? 0 : ' '));
        header(group, element, vr, std::uint32_t(value.size()));
        mBytes.insert(mBytes.end(), value.begin(), value.end());
        return *this;
    }
    DicomDataSet& text(std::uint16_t group, std::uint16_t element, const std::string& vr,
                       const std::string& value)
    {
        return this->element(group, element, vr, Bytes(value.begin(), value.end()));
    }
    DicomDataSet& us(std::uint16_t group, std::uint16_t element, std::uint16_t value)
    {
        Bytes bytes(2);
        put(bytes.data(), value, 2);
        return this->element(group, element, "US", bytes);
    }
    /// A header alone: a sequence or item of undefined length (0xffffffff) or any length.
    DicomDataSet& header(std::uint16_t group, std::uint16_t element, const std::string& vr,
                         std::uint32_t length)
    {
        append(group, 2);
        append(element, 2);
        if (group == 0xfffe || !mExplicit) {
            append(length, 4);
            return *this;
        }
        mBytes.insert(mBytes.end(), vr.begin(), vr.end());
        static const std::string longForm = "OB OD OF OL OV OW SQ SV UC UN UR UT UV";
        if (longForm.find(vr) != std::string::npos) {
            append(0, 2);
            append(length, 4);
        } else {
            append(length, 2);
        }
        return *this;
    }
    DicomDataSet& item(std::uint32_t length = 0xffffffffu)
    {
        return header(0xfffe, 0xe000, "", length);
    }
    DicomDataSet& itemEnd() { return header(0xfffe, 0xe00d, "", 0); }
    DicomDataSet& sequenceEnd() { return header(0xfffe, 0xe0dd, "", 0); }
    DicomDataSet& raw(const Bytes& bytes)
    {
        mBytes.insert(mBytes.end(), bytes.begin(), bytes.end());
        return *this;
    }

    const Bytes& bytes() const { return mBytes; }

private:
    void put(std::uint8_t* at, std::uint32_t value, int size) const
    {
        for (int i = 0; i < size; ++i) at[mBig ? size - 1 - i : i] = std::uint8_t(value >> (8 * i));
    }
    void append(std::uint32_t value, int size)
    {
        std::uint8_t raw[4];
        put(raw, value, size);
        mBytes.insert(mBytes.end(), raw, raw + size);
    }

    bool mExplicit;
    bool mBig;
    Bytes mBytes;
};

/// Preamble, "DICM" and the file meta information (transfer syntax `syntax`), then `dataSet`.
inline Bytes dicomFile(const std::string& syntax, const Bytes& dataSet)
{
    DicomDataSet meta; // always explicit VR little endian
    meta.text(0x0002, 0x0010, "UI", syntax);
    Bytes file(128, 0);
    file.insert(file.end(), {'D', 'I', 'C', 'M'});
    file = concat(file, meta.bytes());
    return concat(file, dataSet);
}

/// A raw deflate stream (RFC 1951, no zlib wrapper) of `data`, as PS3.5 §A.5 deflates a data set.
inline Bytes rawDeflate(const Bytes& data)
{
    z_stream stream{};
    EXPECT_EQ(deflateInit2(&stream, 9, Z_DEFLATED, -15, 9, Z_DEFAULT_STRATEGY), Z_OK);
    Bytes out(deflateBound(&stream, uLong(data.size())) + 64);
    stream.next_in = const_cast<Bytef*>(data.data());
    stream.avail_in = uInt(data.size());
    stream.next_out = out.data();
    stream.avail_out = uInt(out.size());
    EXPECT_EQ(deflate(&stream, Z_FINISH), Z_STREAM_END);
    out.resize(stream.total_out);
    deflateEnd(&stream);
    return out;
}

/// The image elements of a Columns x Rows MONOCHROME2 greyscale slice, before its pixel data.
inline DicomDataSet greyscaleSlice(int columns, int rows, int bitsAllocated, bool explicitVr = true,
                                   bool bigEndian = false)
{
    DicomDataSet ds(explicitVr, bigEndian);
    ds.text(0x0008, 0x0016, "UI", "1.2.840.10008.5.1.4.1.1.4")
        .text(0x0008, 0x0060, "CS", "MR")
        .text(0x0020, 0x000e, "UI", "1.2.826.0.1.3680043.9.7433.27.1")
        .us(0x0028, 0x0002, 1)
        .text(0x0028, 0x0004, "CS", "MONOCHROME2")
        .us(0x0028, 0x0010, std::uint16_t(rows))
        .us(0x0028, 0x0011, std::uint16_t(columns))
        .us(0x0028, 0x0100, std::uint16_t(bitsAllocated))
        .us(0x0028, 0x0101, std::uint16_t(bitsAllocated))
        .us(0x0028, 0x0102, std::uint16_t(bitsAllocated - 1))
        .us(0x0028, 0x0103, 0);
    return ds;
}

} // namespace volclip::test
