// volclip's own DICOM parser (io/src/DicomParser.cpp) through the reader: every encoding and
// layout it reads gives the same values, and damaged files, real ones edited byte by byte
// included, are refused on one line naming the file, never with a crash (which would end this
// test's process).

#include "DicomBytes.h"
#include "DicomWriter.h"
#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/io/DicomSeries.h"
#include "volclip/io/RawImage.h"
#include "volclip/io/ReadLimits.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>

namespace fs = std::filesystem;
namespace io = volclip::io;
namespace test = volclip::test;
using test::Bytes;
using test::DicomDataSet;
using test::expectError;

namespace {

const fs::path kPydicomFiles = "/usr/lib/python3/dist-packages/pydicom/data/test_files";

#define VOLCLIP_REQUIRE_PYDICOM_FILE(path) VOLCLIP_REQUIRE_FILE(path, "python3-pydicom")

constexpr const char* kExplicitLittle = "1.2.840.10008.1.2.1";
constexpr const char* kImplicitLittle = "1.2.840.10008.1.2";
constexpr const char* kExplicitBig = "1.2.840.10008.1.2.2";
constexpr const char* kDeflated = "1.2.840.10008.1.2.1.99";
constexpr const char* kRle = "1.2.840.10008.1.2.5";

/// What reading `path` gave: the image, or the refusal's message.
struct Outcome {
    bool read = false;
    io::RawImage image;
    std::string message;
};

Outcome readOrRefusal(const fs::path& path)
{
    Outcome outcome;
    try {
        outcome.image = io::readImage(path);
        outcome.read = true;
    } catch (const volclip::Error& error) {
        outcome.message = error.what();
    }
    return outcome;
}

/// A refusal as the command line prints it: one line, naming the file first.
void expectOneLineNamingFile(const Outcome& outcome, const fs::path& path, const std::string& edit)
{
    if (outcome.read) {
        // What a damaged file may still give: an image the size its header says.
        EXPECT_GT(outcome.image.bytes.size(), 0u) << edit;
        return;
    }
    EXPECT_EQ(outcome.message.rfind(path.string() + ": ", 0), 0u)
        << edit << ": " << outcome.message;
    EXPECT_EQ(outcome.message.find('\n'), std::string::npos) << edit << ": " << outcome.message;
}

/// Where the data set of a file with preamble and meta information starts: after the group
/// 0002 elements (explicit VR little endian, PS3.10 §7.1) that follow "DICM".
std::size_t dataSetStart(const Bytes& file)
{
    std::size_t at = 132;
    while (at + 8 <= file.size() && file[at] == 0x02 && file[at + 1] == 0x00) {
        const std::string vr(file.begin() + std::ptrdiff_t(at + 4),
                             file.begin() + std::ptrdiff_t(at + 6));
        const bool longForm = vr == "OB" || vr == "UN" || vr == "SQ" || vr == "UT" || vr == "OW";
        const std::size_t length =
            longForm ? std::size_t(file[at + 8]) | std::size_t(file[at + 9]) << 8 |
                           std::size_t(file[at + 10]) << 16 | std::size_t(file[at + 11]) << 24
                     : std::size_t(file[at + 6]) | std::size_t(file[at + 7]) << 8;
        at += (longForm ? 12 : 8) + length;
    }
    return at;
}

/// The first place of `pattern` in `bytes` at or after `from`; bytes.size() when none.
std::size_t find(const Bytes& bytes, const Bytes& pattern, std::size_t from = 0)
{
    const auto it = std::search(bytes.begin() + std::ptrdiff_t(from), bytes.end(), pattern.begin(),
                                pattern.end());
    return std::size_t(it - bytes.begin());
}

/// v(x, y) of the hand-made slices: values with both bytes in use, so that byte order shows.
std::uint16_t handValue(int x, int y)
{
    return std::uint16_t(1000 * y + 37 * x + 5);
}

constexpr int kColumns = 5;
constexpr int kRows = 3;

Bytes handPixels(bool bigEndian)
{
    Bytes pixels;
    for (int y = 0; y < kRows; ++y)
        for (int x = 0; x < kColumns; ++x) {
            const std::uint16_t v = handValue(x, y);
            const std::uint8_t lo = std::uint8_t(v & 0xff), hi = std::uint8_t(v >> 8);
            pixels.push_back(bigEndian ? hi : lo);
            pixels.push_back(bigEndian ? lo : hi);
        }
    return pixels;
}

/// The hand-made 5x3 uint16 slice in one encoding: its data set, pixel data included.
Bytes handDataSet(bool explicitVr, bool bigEndian)
{
    DicomDataSet ds = test::greyscaleSlice(kColumns, kRows, 16, explicitVr, bigEndian);
    ds.element(0x7fe0, 0x0010, "OW", handPixels(bigEndian));
    return ds.bytes();
}

void expectHandValues(const Outcome& outcome, const std::string& what)
{
    ASSERT_TRUE(outcome.read) << what << ": " << outcome.message;
    ASSERT_EQ(outcome.image.grid.dims, glm::ivec3(kColumns, kRows, 1)) << what;
    ASSERT_EQ(outcome.image.type, io::ScalarType::UInt16) << what;
    std::size_t mismatches = 0;
    for (int y = 0; y < kRows; ++y)
        for (int x = 0; x < kColumns; ++x)
            if (outcome.image.storedValue(std::size_t(y * kColumns + x)) != handValue(x, y))
                ++mismatches;
    EXPECT_EQ(mismatches, 0u) << what;
}

/// One PackBits segment (PS3.5 §G.3.1) of `plane`: runs of equal bytes replicated, the rest
/// literal, padded to even length.
Bytes packBits(const Bytes& plane)
{
    Bytes out;
    for (std::size_t i = 0; i < plane.size();) {
        std::size_t run = 1;
        while (i + run < plane.size() && run < 128 && plane[i + run] == plane[i]) ++run;
        if (run >= 2) {
            out.push_back(std::uint8_t(1 - int(run)));
            out.push_back(plane[i]);
            i += run;
            continue;
        }
        std::size_t literal = 1;
        while (i + literal < plane.size() && literal < 128 &&
               !(i + literal + 1 < plane.size() && plane[i + literal] == plane[i + literal + 1]))
            ++literal;
        out.push_back(std::uint8_t(literal - 1));
        out.insert(out.end(), plane.begin() + std::ptrdiff_t(i),
                   plane.begin() + std::ptrdiff_t(i + literal));
        i += literal;
    }
    if (out.size() % 2) out.push_back(0x80); // -128: no operation
    return out;
}

/// The hand-made slice as one RLE frame (PS3.5 Annex G): header, most significant bytes' segment,
/// then the least significant's.
Bytes handRleFrame(std::uint32_t segmentsSaid = 2)
{
    Bytes high, low;
    for (int y = 0; y < kRows; ++y)
        for (int x = 0; x < kColumns; ++x) {
            high.push_back(std::uint8_t(handValue(x, y) >> 8));
            low.push_back(std::uint8_t(handValue(x, y) & 0xff));
        }
    const Bytes first = packBits(high), second = packBits(low);
    test::HeaderWriter header(64, false);
    header.put<std::uint32_t>(0, segmentsSaid);
    header.put<std::uint32_t>(4, 64);
    header.put<std::uint32_t>(8, std::uint32_t(64 + first.size()));
    return test::concat(test::concat(header.bytes(), first), second);
}

/// Encapsulated pixel data (PS3.5 §A.4): an empty basic offset table, then `fragments`.
DicomDataSet& encapsulated(DicomDataSet& ds, const std::vector<Bytes>& fragments)
{
    ds.header(0x7fe0, 0x0010, "OB", 0xffffffffu).item(0);
    for (const Bytes& fragment : fragments) ds.item(std::uint32_t(fragment.size())).raw(fragment);
    ds.sequenceEnd();
    return ds;
}

} // namespace

// The file of issue 27: pydicom's ExplVR_LitEndNoMeta.dcm (no preamble, no meta information)
// with the first element's length made 0xfff0. GDCM's parser aborted on it; volclip's refuses it.
TEST(DicomParserTest, TheFileThatAbortedGdcmIsRefusedNamingTheFile)
{
    const fs::path source = kPydicomFiles / "ExplVR_LitEndNoMeta.dcm";
    VOLCLIP_REQUIRE_PYDICOM_FILE(source);
    const fs::path dir = test::scratchDir("dicom-parser-issue27");
    Bytes bytes = test::readBytes(source);
    bytes[6] = 0xf0;
    bytes[7] = 0xff;
    test::writeBytes(dir / "x.dcm", bytes);
    const Outcome outcome = readOrRefusal(dir / "x.dcm");
    ASSERT_FALSE(outcome.read);
    expectOneLineNamingFile(outcome, dir / "x.dcm", "length 0xfff0");
    EXPECT_NE(outcome.message.find("damaged DICOM: element (0008,0005) says 65520 bytes"),
              std::string::npos)
        << outcome.message;
    // The scan of the one file says the same.
    expectError([&] { io::listDicomSeries(dir / "x.dcm"); }, "x.dcm: damaged DICOM", "65520");
}

// A file without preamble and meta information says nothing of its encoding: the parser guesses
// it from the first element (explicit when bytes 4-5 are a VR, big endian when the group reads
// swapped). Each of pydicom's MR_small encodings, stripped of its first 132 bytes and meta
// information, gives the voxels and geometry of the whole file.
TEST(DicomParserTest, FilesWithoutPreambleAndMetaInformationReadAsWithThem)
{
    const fs::path dir = test::scratchDir("dicom-parser-no-meta");
    for (const char* name : {"MR_small.dcm", "MR_small_implicit.dcm", "MR_small_bigendian.dcm"}) {
        SCOPED_TRACE(name);
        const fs::path source = kPydicomFiles / name;
        VOLCLIP_REQUIRE_PYDICOM_FILE(source);
        const Bytes whole = test::readBytes(source);
        const std::size_t start = dataSetStart(whole);
        ASSERT_GT(start, 132u);
        const fs::path stripped = dir / (std::string("bare_") + name);
        test::writeBytes(stripped, Bytes(whole.begin() + std::ptrdiff_t(start), whole.end()));
        const io::RawImage expected = io::readImage(source);
        const Outcome outcome = readOrRefusal(stripped);
        ASSERT_TRUE(outcome.read) << outcome.message;
        EXPECT_EQ(outcome.image.grid.dims, expected.grid.dims);
        EXPECT_EQ(outcome.image.type, expected.type);
        EXPECT_TRUE(outcome.image.bytes == expected.bytes);
        test::expectMatrixNear(outcome.image.grid.worldFromVoxel, expected.grid.worldFromVoxel,
                               0.0);
    }
    // pydicom's own files without meta information, little and big endian, hold no pixel data:
    // their headers are read (a wrong guess would be refused as damaged).
    for (const char* name : {"ExplVR_LitEndNoMeta.dcm", "ExplVR_BigEndNoMeta.dcm"}) {
        VOLCLIP_REQUIRE_PYDICOM_FILE(kPydicomFiles / name);
        expectError([&] { io::readImage(kPydicomFiles / name); }, name,
                    "DICOM file without pixel data");
    }
}

// One slice, hand-made, in each data set encoding and pixel data layout volclip reads, gives the
// same stored values: explicit and implicit VR little endian, explicit VR big endian, deflated
// (PS3.5 §A.5), without meta information, and RLE (Annex G) in one fragment and split into two
// fragments of one frame.
TEST(DicomParserTest, EveryEncodingOfAHandMadeSliceGivesItsValues)
{
    const fs::path dir = test::scratchDir("dicom-parser-encodings");
    const auto write = [&](const std::string& name, const Bytes& bytes) {
        test::writeBytes(dir / name, bytes);
        return dir / name;
    };
    expectHandValues(
        readOrRefusal(
            write("explicit.dcm", test::dicomFile(kExplicitLittle, handDataSet(true, false)))),
        "explicit VR little endian");
    expectHandValues(
        readOrRefusal(
            write("implicit.dcm", test::dicomFile(kImplicitLittle, handDataSet(false, false)))),
        "implicit VR little endian");
    expectHandValues(
        readOrRefusal(write("big.dcm", test::dicomFile(kExplicitBig, handDataSet(true, true)))),
        "explicit VR big endian");
    expectHandValues(readOrRefusal(write(
                         "deflated.dcm",
                         test::dicomFile(kDeflated, test::rawDeflate(handDataSet(true, false))))),
                     "deflated explicit VR little endian");
    expectHandValues(readOrRefusal(write("bare-implicit.dcm", handDataSet(false, false))),
                     "implicit VR without meta information");
    expectHandValues(readOrRefusal(write("bare-big.dcm", handDataSet(true, true))),
                     "big endian without meta information");

    DicomDataSet rle = test::greyscaleSlice(kColumns, kRows, 16);
    encapsulated(rle, {handRleFrame()});
    expectHandValues(readOrRefusal(write("rle.dcm", test::dicomFile(kRle, rle.bytes()))), "RLE");
    const Bytes frame = handRleFrame();
    DicomDataSet split = test::greyscaleSlice(kColumns, kRows, 16);
    encapsulated(
        split, {Bytes(frame.begin(), frame.begin() + 70), Bytes(frame.begin() + 70, frame.end())});
    expectHandValues(readOrRefusal(write("rle-split.dcm", test::dicomFile(kRle, split.bytes()))),
                     "RLE frame in two fragments");
    // An RLE header that counts three segments for two-byte samples.
    DicomDataSet three = test::greyscaleSlice(kColumns, kRows, 16);
    encapsulated(three, {handRleFrame(3)});
    expectError([&] { io::readImage(write("rle-3.dcm", test::dicomFile(kRle, three.bytes()))); },
                "rle-3.dcm", "RLE data in 3 segments, BitsAllocated 16 needs 2");
}

// Sequences of defined and undefined length, items of both, an undefined-length UN (implicit VR
// inside, PS3.5 §6.2.2) before the image: followed to their ends. Each damage of that structure
// is refused naming what is wrong.
TEST(DicomParserTest, SequencesAreFollowedAndTheirDamageRefused)
{
    const fs::path dir = test::scratchDir("dicom-parser-sequences");
    // (0008,1140) SQ undefined: an undefined-length item holding (0008,1150) and a nested SQ of
    // defined length with one defined-length item; then (0009,1010) UN undefined length.
    const auto sequences = [](bool withSequenceEnd, std::uint32_t nestedLength) {
        DicomDataSet ds;
        ds.text(0x0008, 0x0016, "UI", "1.2.840.10008.5.1.4.1.1.4")
            .header(0x0008, 0x1140, "SQ", 0xffffffffu)
            .item()
            .text(0x0008, 0x1150, "UI", "1.2.3")
            .header(0x0008, 0x1155, "SQ", nestedLength)
            .item(12)
            .text(0x0008, 0x0100, "SH", "CODE")
            .itemEnd();
        if (withSequenceEnd) ds.sequenceEnd();
        DicomDataSet un(false, false);
        un.item().text(0x0008, 0x0100, "", "X1").itemEnd().sequenceEnd();
        ds.header(0x0009, 0x1010, "UN", 0xffffffffu).raw(un.bytes());
        return ds;
    };
    const auto withImage = [&](const DicomDataSet& head) {
        DicomDataSet image = test::greyscaleSlice(kColumns, kRows, 16);
        // The image's elements come after the sequences' (0008,1140) and (0009,1010): the
        // slice's own (0008,0016) and (0008,0060) are dropped from this copy.
        const Bytes tail = image.bytes();
        const std::size_t from = find(tail, {0x20, 0x00, 0x0e, 0x00});
        Bytes bytes =
            test::concat(head.bytes(), Bytes(tail.begin() + std::ptrdiff_t(from), tail.end()));
        DicomDataSet pixels;
        pixels.element(0x7fe0, 0x0010, "OW", handPixels(false));
        return test::dicomFile(kExplicitLittle, test::concat(bytes, pixels.bytes()));
    };
    test::writeBytes(dir / "good.dcm", withImage(sequences(true, 20)));
    expectHandValues(readOrRefusal(dir / "good.dcm"), "sequences before the image");

    // The sequence delimitation item removed: the next element stands where an item belongs.
    test::writeBytes(dir / "open.dcm", withImage(sequences(false, 20)));
    expectError([&] { io::readImage(dir / "open.dcm"); }, "open.dcm: damaged DICOM",
                "stands where a sequence item belongs");
    // The nested sequence says 16 bytes where its item needs 20.
    test::writeBytes(dir / "short.dcm", withImage(sequences(true, 16)));
    expectError([&] { io::readImage(dir / "short.dcm"); }, "short.dcm: damaged DICOM",
                "runs past the end of the item or sequence that holds it");

    // 33 sequences, each in an item of the one before.
    DicomDataSet deep;
    for (int i = 0; i < 33; ++i) deep.header(0x0008, 0x1140, "SQ", 0xffffffffu).item();
    for (int i = 0; i < 33; ++i) deep.itemEnd().sequenceEnd();
    test::writeBytes(dir / "deep.dcm", withImage(deep));
    expectError([&] { io::readImage(dir / "deep.dcm"); }, "deep.dcm: damaged DICOM",
                "sequences nested more than 32 deep");
}

// PS3.5 §7.1 and §6.2: tags ascend and occur once, VRs are the standard's, an undefined length
// belongs to sequences (and encapsulated pixel data) only, and a value volclip keeps is at most
// 4096 bytes.
TEST(DicomParserTest, ElementsThatBreakTheStandardsRulesAreRefusedNamingThem)
{
    const fs::path dir = test::scratchDir("dicom-parser-rules");
    const auto refused = [&](const std::string& name, const DicomDataSet& ds,
                             const std::string& problem) {
        test::writeBytes(dir / name, test::dicomFile(kExplicitLittle, ds.bytes()));
        expectError([&] { io::readImage(dir / name); }, name + ": damaged DICOM", problem);
    };
    DicomDataSet descending;
    descending.text(0x0008, 0x0060, "CS", "MR").text(0x0008, 0x0016, "UI", "1.2");
    refused("descending.dcm", descending,
            "element (0008,0016) follows (0008,0060) (the elements of a data set ascend by tag");
    DicomDataSet twice;
    twice.text(0x0008, 0x0060, "CS", "MR").text(0x0008, 0x0060, "CS", "CT");
    refused("twice.dcm", twice, "element (0008,0060) occurs twice in one data set");
    DicomDataSet unknown;
    unknown.text(0x0008, 0x0060, "XX", "MR");
    refused("vr.dcm", unknown, "element (0008,0060) has an unknown value representation 'XX'");
    DicomDataSet undefined;
    undefined.header(0x0008, 0x103e, "UT", 0xffffffffu);
    refused("undefined.dcm", undefined, "element (0008,103e) has an undefined length");
    DicomDataSet long_;
    long_.text(0x0008, 0x103e, "LT", std::string(5000, 'a'));
    refused("long.dcm", long_, "element (0008,103e) is 5000 bytes long, more than the 4096");
    // An element volclip does not keep may be long: it is skipped unread.
    DicomDataSet skipped = test::greyscaleSlice(kColumns, kRows, 16);
    skipped.text(0x0029, 0x1010, "OB", std::string(100000, 'a'));
    skipped.element(0x7fe0, 0x0010, "OW", handPixels(false));
    test::writeBytes(dir / "skipped.dcm", test::dicomFile(kExplicitLittle, skipped.bytes()));
    expectHandValues(readOrRefusal(dir / "skipped.dcm"), "a long private element");
}

// A deflated data set is inflated into memory at most up to the decoded-size limit plus 16 MiB
// for its header; a small file that inflates to more is refused. The workers of a folder scan
// read under the limits of the thread that scans (a Python call's own): scanned under a small
// limit, the same files are refused.
TEST(DicomParserTest, DeflatedDataSetsInflateWithinTheDecodedSizeLimit)
{
    const fs::path dir = test::scratchDir("dicom-parser-deflate");
    DicomDataSet big = test::greyscaleSlice(kColumns, kRows, 16);
    // 24 MiB of zeros in a private element before the pixel data: about 24 KB deflated.
    big.element(0x0029, 0x1010, "OB", Bytes(std::size_t(24) << 20, 0));
    big.element(0x7fe0, 0x0010, "OW", handPixels(false));
    const Bytes file = test::dicomFile(kDeflated, test::rawDeflate(big.bytes()));
    ASSERT_LT(file.size(), 100000u);
    fs::create_directories(dir / "folder");
    for (int i = 0; i < 6; ++i)
        test::writeBytes(dir / "folder" / ("slice" + std::to_string(i) + ".dcm"), file);
    expectHandValues(readOrRefusal(dir / "folder" / "slice0.dcm"), "deflated, default limits");

    io::ReadLimits small = io::readLimits();
    small.maxDecodedBytes = std::uint64_t(1) << 20;
    const io::ScopedReadLimits scoped(small);
    expectError([&] { io::readImage(dir / "folder" / "slice0.dcm"); }, "slice0.dcm",
                "the deflated data set inflates to more than 17.0 MiB");
    try {
        io::listDicomSeries(dir / "folder");
        ADD_FAILURE() << "the folder was read under a 1 MiB limit";
    } catch (const volclip::Error& error) {
        const std::string message = error.what();
        EXPECT_NE(message.find("6 files could not be read"), std::string::npos) << message;
        EXPECT_NE(message.find("inflates to more than"), std::string::npos) << message;
    }
}

// What follows the pixel data of a deflated data set (padding: 200 MiB of zeros, 200 KB
// deflated) is never inflated, by a scan or a read: both run under a limit of 100 MiB.
TEST(DicomParserTest, DeflatedPaddingAfterThePixelDataIsNotInflated)
{
    const fs::path dir = test::scratchDir("dicom-parser-deflate-padding");
    DicomDataSet slice = test::greyscaleSlice(kColumns, kRows, 16);
    slice.element(0x7fe0, 0x0010, "OW", handPixels(false));
    slice.header(0xfffc, 0xfffc, "OB", std::uint32_t(200) << 20);
    slice.raw(Bytes(std::size_t(200) << 20, 0));
    const Bytes file = test::dicomFile(kDeflated, test::rawDeflate(slice.bytes()));
    ASSERT_LT(file.size(), 1000000u);
    fs::create_directories(dir / "folder");
    test::writeBytes(dir / "folder" / "padded.dcm", file);
    io::ReadLimits limits = io::readLimits();
    limits.maxDecodedBytes = std::uint64_t(100) << 20;
    const io::ScopedReadLimits scoped(limits);
    expectHandValues(readOrRefusal(dir / "folder" / "padded.dcm"), "deflated with padding");
    EXPECT_EQ(io::listDicomSeries(dir / "folder").size(), 1u);
}

// A multi-frame header whose frames times their bytes pass 2^64 (65535 x 65320 x 4 bytes, a
// billion frames) gets no thumbnail: the product is checked before it is formed, so it never
// wraps into a small size that passes the other checks.
TEST(DicomParserTest, AThumbnailOfMoreFramesThanAnyMemoryIsRefused)
{
    const fs::path dir = test::scratchDir("dicom-parser-thumbnail-overflow");
    DicomDataSet ds;
    ds.text(0x0008, 0x0016, "UI", "1.2.840.10008.5.1.4.1.1.4")
        .text(0x0008, 0x0060, "CS", "MR")
        .text(0x0020, 0x000e, "UI", "1.2.826.0.1.3680043.9.7433.27.2")
        .us(0x0028, 0x0002, 1)
        .text(0x0028, 0x0004, "CS", "MONOCHROME2")
        .text(0x0028, 0x0008, "IS", "1077308909")
        .us(0x0028, 0x0010, 65320)
        .us(0x0028, 0x0011, 65535)
        .us(0x0028, 0x0100, 32)
        .us(0x0028, 0x0101, 32)
        .us(0x0028, 0x0102, 31)
        .us(0x0028, 0x0103, 0)
        .element(0x7fe0, 0x0010, "OW", Bytes(2031584, 0));
    test::writeBytes(dir / "frames.dcm", test::dicomFile(kExplicitLittle, ds.bytes()));
    const std::vector<io::DicomSeries> list = io::listDicomSeries(dir / "frames.dcm");
    ASSERT_EQ(list.size(), 1u);
    expectError([&] { io::dicomThumbnail(list.front()); }, "frames.dcm", "no thumbnail of");
}

// A series whose voxel data, all slices together, exceeds readLimits().maxDecodedBytes is refused
// from its headers, naming the folder and the limit; so is a thumbnail's pixel data.
TEST(DicomParserTest, ASeriesAboveTheDecodedSizeLimitIsRefusedFromItsHeaders)
{
    const fs::path dir = test::scratchDir("dicom-parser-limit");
    test::DicomSeriesSpec spec;
    spec.dims = {16, 16, 4}; // 2048 bytes of int16
    spec.worldFromVoxel[2] = glm::dvec4(0, 0, 2, 0);
    spec.stored.assign(16 * 16 * 4, 7);
    test::writeDicomSeries(dir, spec);
    EXPECT_EQ(io::readImage(dir).grid.dims, glm::ivec3(16, 16, 4));
    io::ReadLimits small = io::readLimits();
    small.maxDecodedBytes = 2000;
    const io::ScopedReadLimits scoped(small);
    expectError([&] { io::readImage(dir); }, dir.string() + ": the voxel data of the series needs",
                "more than the limit of");
    const std::vector<io::DicomSeries> list = io::listDicomSeries(dir);
    ASSERT_EQ(list.size(), 1u);
    small.maxDecodedBytes = 100;
    const io::ScopedReadLimits smaller(small);
    expectError([&] { io::dicomThumbnail(list.front()); }, "the pixel data needs",
                "more than the limit of");
}

// Compressed frames whose codestream disagrees with the header (size, components, sample
// precision) are refused before GDCM's codecs see them: those assert, or write past the end of
// their output, on such input.
TEST(DicomParserTest, CodestreamsUnlikeTheHeaderAreRefusedBeforeTheCodec)
{
    const fs::path dir = test::scratchDir("dicom-parser-codestreams");
    struct Case {
        const char* file;
        Bytes marker;       // the marker segment to edit
        std::size_t offset; // of the byte to change, from the marker
        std::uint8_t value;
        std::string problem;
    };
    const std::vector<Case> cases = {
        // JPEG-LS SOF55: P, Y (2), X (2): X from 64 to 65.
        {"MR_small_jpeg_ls_lossless.dcm",
         {0xff, 0xf7},
         8,
         65,
         "the JPEG-LS pixel data is 65x64, the header says 64x64"},
        // JPEG SOF1 of JPGExtended (12-bit, 256 x 1024): Nf from 1 to 3.
        {"JPGExtended.dcm", {0xff, 0xc1}, 9, 3, "the JPEG pixel data has 3 components"},
        // JPEG 2000 SIZ: Ssiz of the component, 16-bit signed to 8-bit.
        {"MR_small_jp2klossless.dcm",
         {0xff, 0x4f, 0xff, 0x51},
         42,
         0x87,
         "the JPEG 2000 pixel data has 8-bit samples, the header says BitsAllocated 16"},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.file);
        VOLCLIP_REQUIRE_PYDICOM_FILE(kPydicomFiles / c.file);
        Bytes bytes = test::readBytes(kPydicomFiles / c.file);
        const std::size_t at = find(bytes, c.marker, dataSetStart(bytes));
        ASSERT_LT(at + c.offset, bytes.size());
        bytes[at + c.offset] = c.value;
        test::writeBytes(dir / c.file, bytes);
        expectError([&] { io::readImage(dir / c.file); }, c.file, c.problem);
    }
}

// What DicomFuzzer found: a reserved marker (T.81 Table B.1: 0x02-0xbf) right after a JPEG frame
// header. libjpeg skips it, and GDCM's 12-bit codec then asserts and aborts the process; the
// reader refuses the codestream before GDCM sees it.
TEST(DicomParserTest, AReservedMarkerAfterTheJpegFrameHeaderIsRefusedBeforeTheCodec)
{
    VOLCLIP_REQUIRE_PYDICOM_FILE(kPydicomFiles / "JPGExtended.dcm");
    Bytes bytes = test::readBytes(kPydicomFiles / "JPGExtended.dcm");
    const std::size_t frame = find(bytes, {0xff, 0xc1}, dataSetStart(bytes)); // SOF1, 12-bit
    ASSERT_LT(frame + 4, bytes.size());
    const std::size_t next = frame + 2 + (std::size_t(bytes[frame + 2]) << 8 | bytes[frame + 3]);
    ASSERT_LT(next + 1, bytes.size());
    ASSERT_EQ(bytes[next], 0xff) << "the frame header is followed by a marker";
    const fs::path path = test::scratchDir("dicom-parser-reserved-marker") / "JPGExtended.dcm";
    for (const std::uint8_t reserved :
         {std::uint8_t(0x02), std::uint8_t(0x4f), std::uint8_t(0xbf)}) {
        SCOPED_TRACE(int(reserved));
        bytes[next + 1] = reserved;
        test::writeBytes(path, bytes);
        expectError(
            [&] { io::readImage(path); }, "JPGExtended.dcm",
            "cannot decode the JPEG pixel data (no JPEG frame header before its first scan)");
    }
}

// Real files edited as damage and fuzzers edit them: one byte inverted at each place of the
// header and at places of the pixel data, and the file cut at many lengths. Each is read (an
// image the size its header says) or refused on one line naming the file; none crashes. A file
// cut inside its header is always refused.
TEST(DicomParserTest, RealFilesEditedByteByByteAreReadOrRefusedOnOneLine)
{
    const fs::path dir = test::scratchDir("dicom-parser-edits");
    const std::vector<const char*> names = {"MR_small.dcm",
                                            "MR_small_implicit.dcm",
                                            "MR_small_bigendian.dcm",
                                            "MR_small_RLE.dcm",
                                            "MR_small_jpeg_ls_lossless.dcm",
                                            "MR_small_jp2klossless.dcm",
                                            "JPGExtended.dcm",
                                            "image_dfl.dcm",
                                            "rtplan.dcm",
                                            "ExplVR_LitEndNoMeta.dcm"};
    std::size_t variants = 0, refusals = 0;
    for (const char* name : names) {
        SCOPED_TRACE(name);
        VOLCLIP_REQUIRE_PYDICOM_FILE(kPydicomFiles / name);
        const Bytes original = test::readBytes(kPydicomFiles / name);
        const fs::path path = dir / name;
        const std::size_t header = std::min<std::size_t>(original.size(), 1200);
        const auto check = [&](const Bytes& bytes, const std::string& edit) {
            test::writeBytes(path, bytes);
            const Outcome outcome = readOrRefusal(path);
            expectOneLineNamingFile(outcome, path, edit);
            ++variants;
            if (!outcome.read) ++refusals;
            return outcome;
        };
        for (std::size_t at = 0; at < original.size(); at += at < 500 ? 1 : at < header ? 7 : 211) {
            Bytes bytes = original;
            bytes[at] ^= 0xff;
            check(bytes, "byte " + std::to_string(at) + " inverted");
        }
        const std::size_t start =
            std::string(name) == "ExplVR_LitEndNoMeta.dcm" ? 0 : dataSetStart(original);
        for (std::size_t cut = 0; cut < original.size(); cut += cut < header ? 3 : 397) {
            const Outcome outcome =
                check(Bytes(original.begin(), original.begin() + std::ptrdiff_t(cut)),
                      "cut at " + std::to_string(cut));
            // Cut before the data set's first element ends: nothing an image could come from.
            if (cut < start + 8) {
                EXPECT_FALSE(outcome.read) << "cut at " << cut;
            }
        }
    }
    // The edits reach the checks: most of them are refused.
    EXPECT_GT(refusals, variants / 4) << refusals << " of " << variants;
}

// The targeted edits of issue 27 on MR_small (explicit VR little endian): Rows' tag, its VR and
// its length changed, and the sequence delimiter of an undefined-length sequence removed.
TEST(DicomParserTest, ATagAVrALengthAndADelimiterEditedAreRefused)
{
    const fs::path source = kPydicomFiles / "MR_small.dcm";
    VOLCLIP_REQUIRE_PYDICOM_FILE(source);
    const fs::path dir = test::scratchDir("dicom-parser-targeted");
    const Bytes original = test::readBytes(source);
    const Bytes rows = {0x28, 0x00, 0x10, 0x00, 'U', 'S', 0x02, 0x00};
    const std::size_t at = find(original, rows);
    ASSERT_LT(at, original.size());
    const auto edited = [&](std::size_t offset, std::uint8_t value) {
        Bytes bytes = original;
        bytes[at + offset] = value;
        test::writeBytes(dir / "edited.dcm", bytes);
        return dir / "edited.dcm";
    };
    // Rows' element number 0x0010 made 0x0001: it now comes before (0028,0004).
    expectError([&] { io::readImage(edited(2, 0x01)); }, "edited.dcm: damaged DICOM",
                "element (0028,0001) follows (0028,0004)");
    expectError([&] { io::readImage(edited(4, 'u')); }, "edited.dcm: damaged DICOM",
                "element (0028,0010) has no value representation");
    // Length 2 made 0x7f02: past the end of the file.
    expectError([&] { io::readImage(edited(7, 0x7f)); }, "edited.dcm: damaged DICOM",
                "element (0028,0010) says 32514 bytes");
    // The delimiter of an undefined-length sequence, in a hand-made file.
    DicomDataSet ds;
    ds.header(0x0008, 0x1140, "SQ", 0xffffffffu).item().text(0x0008, 0x1150, "UI", "1.2").itemEnd();
    test::writeBytes(dir / "open.dcm", test::dicomFile(kExplicitLittle, ds.bytes()));
    expectError([&] { io::readImage(dir / "open.dcm"); }, "open.dcm: damaged DICOM",
                "the file ends inside a sequence of undefined length");
}
