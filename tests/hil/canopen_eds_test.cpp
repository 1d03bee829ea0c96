// CiA 306 EDS loader: a good file with every supported feature, the project's drive EDS, and one
// broken file per error class, each checked for the section, key and reason in the message.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "canopen_test_util.hpp"
#include "exo/hil/canopen/eds.hpp"

namespace exo::hil::canopen {
namespace {

TEST(EdsTest, LoadsTheTestSlaveWithNodeIdResolved) {
  const EdsDevice dev = LoadEdsDevice(testing_util::DataDir() / "canopen_slave.eds", 5);
  const ObjectDictionary& od = dev.od;
  EXPECT_EQ(od.Get<std::uint32_t>(0x1000, 0), 0x00020192U);
  EXPECT_EQ(od.GetString(0x1008, 0), "exohil test slave");
  EXPECT_EQ(od.Get<std::uint32_t>(0x1014, 0), 0x85U);
  EXPECT_EQ(od.Get<std::uint32_t>(0x1400, 1), 0x205U);
  EXPECT_EQ(od.Get<std::uint32_t>(0x1401, 1), 0x80000305U);
  EXPECT_EQ(od.Get<std::uint32_t>(0x1800, 1), 0x185U);
  EXPECT_EQ(od.Get<std::uint32_t>(0x1A00, 2), 0x60640020U);
  EXPECT_EQ(od.Get<std::uint8_t>(0x1A00, 0), 3U);
  EXPECT_EQ(od.Get<std::int16_t>(0x6071, 0), 0);
  const Entry* tt = od.Find(0x6071, 0);
  ASSERT_NE(tt, nullptr);
  EXPECT_EQ(tt->access, Access::kRww);
  EXPECT_TRUE(tt->pdo_mappable);
  EXPECT_TRUE(tt->has_low && tt->has_high);
  EXPECT_EQ(DecodeValue<std::int16_t>(tt->low), -1000);
  EXPECT_EQ(DecodeValue<std::int16_t>(tt->high), 1000);
  const auto block = od.Value(*od.Position(0x2002, 0));
  ASSERT_EQ(block.size(), 10U);
  EXPECT_EQ(block[0], 0x01);
  EXPECT_EQ(block[9], 0x0A);
  EXPECT_EQ(od.FindObject(0x1018)->type, ObjectType::kRecord);
  EXPECT_EQ(od.FindObject(0x1018)->name, "Identity object");
  EXPECT_EQ(od.FindObject(0x1018)->entry_count, 5U);
  EXPECT_EQ(dev.device_info.at("ProductName"), "exohil test slave");
}

TEST(EdsTest, ResolvesNodeIdOctalParameterValueAndCompactArrays) {
  const ObjectDictionary od = LoadEds(testing_util::DataDir() / "canopen_good_minimal.eds", 0x21);
  // ParameterValue (DCF) wins over DefaultValue; both are 0x180 + node id.
  EXPECT_EQ(od.Get<std::uint16_t>(0x6041, 0), 0x1A1U);
  // CompactSubObj=3: sub 0 = 3, subs 1..3 INTEGER16 rw, default 017 (octal 15), [2000Value]
  // overrides sub 2, [2000Name] names sub 3.
  EXPECT_EQ(od.Get<std::uint8_t>(0x2000, 0), 3U);
  EXPECT_EQ(od.Get<std::int16_t>(0x2000, 1), 15);
  EXPECT_EQ(od.Get<std::int16_t>(0x2000, 2), -5);
  EXPECT_EQ(od.Get<std::int16_t>(0x2000, 3), 15);
  EXPECT_EQ(od.Find(0x2000, 1)->name, "Compact array1");
  EXPECT_EQ(od.Find(0x2000, 3)->name, "Third element");
  EXPECT_EQ(DecodeValue<std::int16_t>(od.Find(0x2000, 1)->low), -16);
  EXPECT_EQ(od.FindObject(0x2000)->type, ObjectType::kArray);
}

TEST(EdsTest, LoadsTheProjectDriveEds) {
  const ObjectDictionary od =
      LoadEds(std::filesystem::path(EXO_SOURCE_DIR) / "config/devices/cst_drive.eds", 9);
  EXPECT_EQ(od.Get<std::uint32_t>(0x1000, 0), 0x00020192U);
  EXPECT_EQ(od.Get<std::uint32_t>(0x1400, 1).value_or(0) & 0x7FFU, 0x209U);
}

TEST(EdsTest, RejectsBadNodeId) {
  EXPECT_THROW(LoadEds(testing_util::DataDir() / "canopen_slave.eds", 0), std::invalid_argument);
  EXPECT_THROW(LoadEds(testing_util::DataDir() / "canopen_slave.eds", 128), std::invalid_argument);
}

TEST(EdsTest, MissingFileNamesTheFile) {
  try {
    LoadEds(testing_util::DataDir() / "no_such_file.eds", 1);
    FAIL() << "no exception";
  } catch (const EdsError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_file.eds"), std::string::npos) << e.what();
  }
}

struct BrokenCase {
  const char* file;
  const char* section;  // EdsError::Section(), "" when none
  const char* key;      // EdsError::Key(), "" when none
  int line;             // EdsError::Line(), counted in the file by hand; 0 = not checked
  const char* reason;   // substring of what()
};

class EdsBrokenTest : public testing::TestWithParam<BrokenCase> {};

TEST_P(EdsBrokenTest, FailsNamingSectionKeyAndReason) {
  const BrokenCase& c = GetParam();
  try {
    LoadEds(testing_util::DataDir() / c.file, 3);
    FAIL() << c.file << " loaded";
  } catch (const EdsError& e) {
    const std::string what = e.what();
    SCOPED_TRACE(what);
    EXPECT_EQ(e.Section(), c.section);
    EXPECT_EQ(e.Key(), c.key);
    if (c.line != 0) {
      EXPECT_EQ(e.Line(), c.line);
    }
    EXPECT_NE(what.find(c.file), std::string::npos);
    if (*c.section != '\0') {
      EXPECT_NE(what.find("[" + std::string(c.section) + "]"), std::string::npos);
    }
    if (*c.key != '\0') {
      EXPECT_NE(what.find(std::string(c.key) + ":"), std::string::npos);
    }
    EXPECT_NE(what.find(c.reason), std::string::npos);
  }
}

// Line numbers were counted in the files (grep -n): [6041] is on line 47 of every broken file,
// its DataType on 50, AccessType on 51, DefaultValue on 52.
INSTANTIATE_TEST_SUITE_P(
    BrokenFiles, EdsBrokenTest,
    testing::Values(
        BrokenCase{"canopen_bad_datatype.eds", "6041", "DataType", 50,
                   "unknown data type '0x0099'"},
        BrokenCase{"canopen_bad_number.eds", "6041", "DefaultValue", 52,
                   "'12x'; expected an integer"},
        BrokenCase{"canopen_missing_key.eds", "6041", "AccessType", 47, "missing; expected"},
        BrokenCase{"canopen_bad_subnumber.eds", "1018", "SubNumber", 33,
                   "is 3 but the file has 2 [1018subS] sections"},
        BrokenCase{"canopen_default_outside_limits.eds", "6041", "DefaultValue", 52,
                   "2000 is above HighLimit 1000"},
        BrokenCase{"canopen_duplicate_object.eds", "OptionalObjects", "2", 14,
                   "duplicate object 0x1000 (already listed in [MandatoryObjects] key 1)"},
        BrokenCase{"canopen_duplicate_key.eds", "6041", "AccessType", 52,
                   "given twice (also on line 51"},
        BrokenCase{"canopen_duplicate_key_case.eds", "6041", "accesstype", 52, "given twice"},
        BrokenCase{"canopen_bad_access.eds", "6041", "AccessType", 51,
                   "'rx'; expected one of ro, wo, rw, rwr, rww, const"},
        BrokenCase{"canopen_value_out_of_range.eds", "6041", "DefaultValue", 52,
                   "'300' is out of range; expected an integer in 0..255 for UNSIGNED8"},
        BrokenCase{"canopen_bad_line.eds", "6041", "", 51,
                   "'=' character not found in line; expected key=value"},
        BrokenCase{"canopen_missing_section.eds", "", "", 0,
                   "object 0x6077 is listed but has no section"},
        BrokenCase{"canopen_unlisted_object.eds", "2001", "", 0, "object 0x2001 is not listed"},
        BrokenCase{"canopen_duplicate_section_case.eds", "1018SUB1", "", 0,
                   "section given twice (also as [1018sub1]"}),
    [](const testing::TestParamInfo<BrokenCase>& param_info) {
      std::string name = param_info.param.file;
      name = name.substr(8, name.size() - 8 - 4);  // strip "canopen_" and ".eds"
      for (char& ch : name) {
        if (ch == '_') ch = 'X';
      }
      return name;
    });

}  // namespace
}  // namespace exo::hil::canopen
