#include "exo/hil/candump_log.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <sstream>

#include "scratch_dir.hpp"

namespace exo::hil {
namespace {

CanFrame Parse(std::string_view text) {
  CanFrame f;
  const std::string reason = ParseCanFrame(text, f);
  EXPECT_EQ(reason, "") << text;
  return f;
}

// The examples of can-utils' lib.h, which define the compact frame format.
TEST(CandumpFormatTest, ParsesTheCanUtilsExamples) {
  const CanFrame ext = Parse("12345678#112233");
  EXPECT_TRUE(ext.extended);
  EXPECT_EQ(ext.id, 0x12345678U);
  EXPECT_EQ(ext.len, 3);
  EXPECT_EQ(ext.data[2], 0x33);

  const CanFrame rtr = Parse("12345678#R");
  EXPECT_TRUE(rtr.remote);
  EXPECT_EQ(rtr.len, 0);
  EXPECT_EQ(Parse("12345678#R5").len, 5);

  const CanFrame sep = Parse("123#11.22.33.44.55.66.77.88");
  EXPECT_FALSE(sep.extended);
  EXPECT_EQ(sep.len, 8);
  EXPECT_EQ(sep.data[7], 0x88);

  const CanFrame err = Parse("32345678#112233");
  EXPECT_TRUE(err.error);
  EXPECT_EQ(err.id, 0x12345678U);

  const CanFrame fd = Parse("123##0112233");
  EXPECT_TRUE(fd.fd);
  EXPECT_EQ(fd.fd_flags, 0);
  EXPECT_EQ(fd.len, 3);
  EXPECT_EQ(Parse("123##2112233").fd_flags, kCanFdEsi);
}

TEST(CandumpFormatTest, FormatsLikeCandump) {
  EXPECT_EQ(FormatCanFrame(CanFrame::Classic(0x603, {0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0})),
            "603#2F6060000A000000");
  EXPECT_EQ(FormatCanFrame(CanFrame::Classic(0x80, {})), "080#");
  EXPECT_EQ(FormatCanFrame(CanFrame::Classic(0x1ABCDE, {0xDE, 0xAD})), "001ABCDE#DEAD");
  EXPECT_EQ(FormatCanFrame(CanFrame::Remote(0x123, 4)), "123#R4");
  EXPECT_EQ(FormatCanFrame(CanFrame::Remote(0x123)), "123#R");
  CanFrame fd;
  fd.id = 0x123;
  fd.fd = true;
  fd.fd_flags = kCanFdBrs;
  fd.len = 12;
  fd.data[11] = 0xAB;
  EXPECT_EQ(FormatCanFrame(fd), "123##10000000000000000000000AB");
  CanFrame err;
  err.error = true;
  err.id = can_err::kBusOff;
  err.len = 8;
  EXPECT_EQ(FormatCanFrame(err), "20000040#0000000000000000");
  const CandumpRecord rec{1436509052249713, "vcan0", CanFrame::Classic(0x703, {0x05})};
  EXPECT_EQ(FormatCandumpLine(rec), "(1436509052.249713) vcan0 703#05");
  const CandumpRecord early{1000000000000001, "can1", CanFrame::Classic(0x703, {0x05})};
  EXPECT_EQ(FormatCandumpLine(early), "(1000000000.000001) can1 703#05");
}

TEST(CandumpFormatTest, EveryFrameKindRoundTrips) {
  std::vector<CanFrame> frames = {CanFrame::Classic(0x000, {0x01, 0x03}),
                                  CanFrame::Classic(0x7FF, {1, 2, 3, 4, 5, 6, 7, 8}),
                                  CanFrame::Classic(0x1FFFFFFF, {0xFF}, true),
                                  CanFrame::Classic(0x5, {}, true), CanFrame::Remote(0x181, 8)};
  CanFrame fd;
  fd.id = 0x10;
  fd.fd = true;
  fd.len = 64;
  for (std::size_t i = 0; i < 64; ++i) fd.data[i] = static_cast<std::uint8_t>(i * 3);
  frames.push_back(fd);
  CanFrame err;
  err.error = true;
  err.id = can_err::kCtrl | can_err::kProt;
  err.len = 8;
  err.data[1] = can_err::kCtrlRxPassive;
  frames.push_back(err);
  for (const CanFrame& f : frames) {
    ASSERT_TRUE(f.Valid());
    const CandumpRecord rec{1700000000123456, "vcan2", f};
    CandumpRecord back;
    ASSERT_EQ(ParseCandumpLine(FormatCandumpLine(rec), back), "");
    EXPECT_EQ(back, rec) << FormatCandumpLine(rec);
  }
}

TEST(CandumpFormatTest, CorruptLinesGiveAReasonAndNeverACrash) {
  const std::pair<const char*, const char*> cases[] = {
      {"", "must start with '('"},
      {"(1.000000 vcan0 123#00", "without ')'"},
      {"(1.0) vcan0 123#00", "6 decimals"},
      {"(x.000000) vcan0 123#00", "not a number"},
      {"(1.000000) vcan0", "iface ID#DATA"},
      {"(1.000000) vcan0 12#00", "3 (11-bit) or 8 (29-bit)"},
      {"(1.000000) vcan0 800#00", "above 0x7FF"},
      {"(1.000000) vcan0 123#0", "odd number"},
      {"(1.000000) vcan0 123#GG", "not hexadecimal"},
      {"(1.000000) vcan0 123#112233445566778899", "more than 8"},
      {"(1.000000) vcan0 123#R9", "DLC must be 0..8"},
      {"(1.000000) vcan0 123##1112233445566778899", "not a valid DLC length"},
      {"(1.000000) vcan0 12300", "missing '#'"},
      {"(1.000000) vcan0 123#00 garbage", "unexpected text"},
      // from_chars alone would accept these signs (and lose the one of "-0").
      {"(1.-00001) vcan0 123#00", "not a number"},
      {"(-0.000001) vcan0 123#00", "not a number"},
      {"(1.000000) vcan0 123##8AA", "undefined bit 0x8"},
  };
  for (const auto& [line, reason] : cases) {
    CandumpRecord rec;
    const std::string got = ParseCandumpLine(line, rec);
    EXPECT_NE(got.find(reason), std::string::npos) << "line '" << line << "' gave '" << got << "'";
  }
}

// Found by the candump fuzz target (tests/fuzz): seconds whose microseconds overflow an int64
// were multiplied anyway (signed overflow, undefined behaviour).
TEST(CandumpLogTest, RejectsTimestampBeyondInt64Microseconds) {
  const std::pair<const char*, const char*> cases[] = {
      {"(170000000000000.000000) vcan0 123#11", "timestamp above 9223372036854.775807 s"},
      {"(9223372036854.775808) vcan0 123#11", "timestamp above 9223372036854.775807 s"},
  };
  for (const auto& [line, reason] : cases) {
    CandumpRecord rec;
    const std::string got = ParseCandumpLine(line, rec);
    EXPECT_NE(got.find(reason), std::string::npos) << "line '" << line << "' gave '" << got << "'";
  }
}

TEST(CandumpLogTest, AcceptsTheLargestTimestampInInt64Microseconds) {
  CandumpRecord rec;
  EXPECT_EQ(ParseCandumpLine("(9223372036854.775807) vcan0 123#11", rec), "");
  EXPECT_EQ(rec.stamp_us, std::numeric_limits<std::int64_t>::max());
}

TEST(CandumpLogTest, StrictReadNamesSourceAndLine) {
  std::istringstream in(
      "(1.000000) vcan0 080#\n"
      "\n"
      "# a comment\n"
      "(1.000100) vcan0 183#GARBAGE\n");
  try {
    ReadCandumpLog(in, "run.log");
    FAIL() << "expected CandumpParseError";
  } catch (const CandumpParseError& e) {
    EXPECT_EQ(e.error().line, 4U);
    EXPECT_NE(std::string(e.what()).find("run.log:4:"), std::string::npos) << e.what();
  }
}

TEST(CandumpLogTest, SkipPolicyKeepsEveryGoodLineAndCountsTheBadOnes) {
  std::istringstream in(
      "(1.000000) vcan0 080#\n"
      "(1.000100) vcan0 183#GARBAGE\n"
      "(1.000200) vcan1 183#2700393000000000\n");
  const CandumpLog log = ReadCandumpLog(in, "run.log", CorruptLine::kSkip);
  ASSERT_EQ(log.records.size(), 2U);
  ASSERT_EQ(log.errors.size(), 1U);
  EXPECT_EQ(log.errors[0].line, 2U);
  EXPECT_EQ(log.records[1].iface, "vcan1");
  EXPECT_EQ(log.records[1].stamp_us, 1000200);
}

TEST(CandumpLogTest, WriterOutputReadsBackIdentically) {
  const auto path = ::exo::test::ScratchDir() / "exohil_candump_writer_test.log";
  std::vector<CandumpRecord> written;
  {
    CandumpWriter w(path);
    for (std::uint8_t i = 0; i < 20; ++i) {
      written.push_back({1700000000000000 + std::int64_t{i} * 1000, "vcan0",
                         CanFrame::Classic(0x180U + i, {i, static_cast<std::uint8_t>(~i)})});
      w.Write(written.back());
    }
    EXPECT_EQ(w.LinesWritten(), 20U);
  }
  const CandumpLog log = ReadCandumpLog(path);
  EXPECT_EQ(log.records, written);
  std::filesystem::remove(path);
}

TEST(CandumpFormatTest, AnInvalidLengthDoesNotReadPastThePayload) {
  CanFrame f = CanFrame::Classic(0x123, {0xAB});
  f.len = 200;  // not Valid(): the array holds 64 bytes
  const std::string text = FormatCanFrame(f);
  EXPECT_EQ(text.size(), 4U + 2 * kCanFdMaxDlen) << text;
  EXPECT_EQ(text.substr(0, 6), "123#AB");
}

TEST(CandumpFormatTest, FdfFlagOfNewerKernelsIsAcceptedAndDropped) {
  // CANFD_FDF (0x04) + BRS (0x01): what candump prints for a BRS frame on kernels that set FDF.
  const CanFrame f = Parse("123##5AABB");
  EXPECT_TRUE(f.fd);
  EXPECT_EQ(f.fd_flags, kCanFdBrs);
  EXPECT_EQ(f.len, 2);
  EXPECT_EQ(FormatCanFrame(f), "123##1AABB");
}

TEST(CandumpLogTest, WriterReportsAFullDiskAtTheLineThatIsLost) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  CandumpWriter w("/dev/full");  // every write fails with ENOSPC
  const CandumpRecord r{1700000000000000, "vcan0", CanFrame::Classic(0x183, {1, 2, 3, 4})};
  try {
    // The stream buffers a few kB: the failure shows once the buffer is written out.
    for (int i = 0; i < 100000; ++i) w.Write(r);
    FAIL() << "100000 lines written to /dev/full without an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/full: write failed after"), std::string::npos)
        << e.what();
  }
  EXPECT_LT(w.LinesWritten(), 100000U);
}

TEST(CandumpLogTest, UnopenableFilesAreNamed) {
  EXPECT_THROW(
      {
        try {
          ReadCandumpLog(std::filesystem::path("/nonexistent/dir/x.log"));
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/x.log"), std::string::npos);
          throw;
        }
      },
      std::runtime_error);
}

}  // namespace
}  // namespace exo::hil
