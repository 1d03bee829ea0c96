// IniFile alone: sections, keys and values with their line numbers, the syntax rules (trimming,
// comments, case-insensitive look-up) and each syntax error naming file, line, section and key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "canopen_test_util.hpp"
#include "exo/hil/canopen/eds.hpp"
#include "exo/hil/canopen/ini_file.hpp"

namespace exo::hil::canopen {
namespace {

IniFile ParseText(const std::string& text) {
  std::istringstream in(text);
  return IniFile::Parse(in, "test.eds");
}

/// The EdsError that parsing `text` throws (fails the test when none).
EdsError ParseError(const std::string& text) {
  try {
    ParseText(text);
  } catch (const EdsError& e) {
    return e;
  }
  ADD_FAILURE() << "no exception for:\n" << text;
  return EdsError("", "", "", 0, "");
}

TEST(IniFileTest, KeepsSectionsKeysValuesAndTheirLines) {
  const IniFile ini = ParseText(
      "; comment\n"
      "[FileInfo]\n"
      "FileName = test.eds\n"
      "\n"
      "  [1000]  \n"
      "ParameterName=Device type\n"
      "# another comment\n"
      "DefaultValue=\n");
  ASSERT_EQ(ini.Sections().size(), 2U);
  const IniSection& info = ini.Sections()[0];
  EXPECT_EQ(info.name, "FileInfo");
  EXPECT_EQ(info.line, 2);
  ASSERT_EQ(info.keys.size(), 1U);
  EXPECT_EQ(info.keys[0].name, "FileName");
  EXPECT_EQ(info.keys[0].value, "test.eds");
  EXPECT_EQ(info.keys[0].line, 3);
  const IniSection& object = ini.Sections()[1];
  EXPECT_EQ(object.name, "1000");
  EXPECT_EQ(object.line, 5);
  ASSERT_EQ(object.keys.size(), 2U);
  EXPECT_EQ(object.keys[0].value, "Device type");
  EXPECT_EQ(object.keys[1].name, "DefaultValue");
  EXPECT_EQ(object.keys[1].value, "");
  EXPECT_EQ(object.keys[1].line, 8);
  EXPECT_EQ(ini.Path(), "test.eds");
}

TEST(IniFileTest, LooksUpSectionsAndKeysIgnoringCase) {
  const IniFile ini = ParseText("[1A00sub1]\nDataType=0x0007\n");
  const IniSection* s = ini.Find("1a00SUB1");
  ASSERT_NE(s, nullptr);
  const IniKey* k = s->Find("datatype");
  ASSERT_NE(k, nullptr);
  EXPECT_EQ(k->value, "0x0007");
  EXPECT_EQ(s->Find("AccessType"), nullptr);
  EXPECT_EQ(ini.Find("1A01"), nullptr);
}

TEST(IniFileTest, SplitsAtTheFirstEqualsSignAndIgnoresTextAfterTheBracket) {
  const IniFile ini = ParseText("[Comments] trailing text\nLine1=a=b\n");
  ASSERT_EQ(ini.Sections().size(), 1U);
  EXPECT_EQ(ini.Sections()[0].name, "Comments");
  EXPECT_EQ(ini.Sections()[0].keys[0].value, "a=b");
}

TEST(IniFileTest, AcceptsAnEmptySectionAndCarriageReturns) {
  const IniFile ini = ParseText("[Empty]\r\n[Next]\r\nKey=1\r\n");
  ASSERT_EQ(ini.Sections().size(), 2U);
  EXPECT_TRUE(ini.Sections()[0].keys.empty());
  EXPECT_EQ(ini.Sections()[1].keys[0].value, "1");
}

TEST(IniFileTest, LineWithoutEqualsSignNamesLineAndSection) {
  const EdsError e = ParseError("[6041]\nDataType=0x0006\nAccessType ro\n");
  EXPECT_EQ(e.Line(), 3);
  EXPECT_EQ(e.Section(), "6041");
  EXPECT_NE(std::string(e.what()).find("test.eds:3: [6041] '=' character not found in line"),
            std::string::npos)
      << e.what();
}

TEST(IniFileTest, DuplicateKeyInAnySpellingNamesBothLines) {
  const EdsError e = ParseError("[6041]\nAccessType=ro\nDataType=0x0006\naccesstype=rw\n");
  EXPECT_EQ(e.Line(), 4);
  EXPECT_EQ(e.Section(), "6041");
  EXPECT_EQ(e.Key(), "accesstype");
  EXPECT_NE(std::string(e.what()).find("given twice (also on line 2"), std::string::npos)
      << e.what();
}

TEST(IniFileTest, DuplicateSectionInAnySpellingNamesTheFirst) {
  const EdsError e = ParseError("[1018sub1]\nA=1\n[1018SUB1]\nB=2\n");
  EXPECT_EQ(e.Line(), 3);
  EXPECT_EQ(e.Section(), "1018SUB1");
  EXPECT_NE(std::string(e.what()).find("also as [1018sub1] on line 1"), std::string::npos)
      << e.what();
}

TEST(IniFileTest, KeyBeforeAnySectionIsAnError) {
  const EdsError e = ParseError("\nFileName=x.eds\n[FileInfo]\n");
  EXPECT_EQ(e.Line(), 2);
  EXPECT_EQ(e.Key(), "FileName");
  EXPECT_NE(std::string(e.what()).find("outside of any section"), std::string::npos) << e.what();
}

TEST(IniFileTest, UnmatchedBracketAndEmptyKeyAreErrors) {
  const EdsError bracket = ParseError("[FileInfo\nA=1\n");
  EXPECT_EQ(bracket.Line(), 1);
  EXPECT_NE(std::string(bracket.what()).find("unmatched '['"), std::string::npos);
  const EdsError key = ParseError("[FileInfo]\n=1\n");
  EXPECT_EQ(key.Line(), 2);
  EXPECT_NE(std::string(key.what()).find("no key before '='"), std::string::npos);
}

TEST(IniFileTest, MissingFileNamesIt) {
  try {
    IniFile::Read(testing_util::DataDir() / "no_such_file.eds");
    FAIL() << "no exception";
  } catch (const EdsError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_file.eds: does not exist"), std::string::npos)
        << e.what();
  }
}

TEST(IniFileTest, AFolderOrAnEmptyFileIsRefusedNamingIt) {
  // Before 2026-12-24 a folder read as an empty EDS and failed later on a missing object.
  try {
    IniFile::Read(testing_util::DataDir());
    FAIL() << "no exception";
  } catch (const EdsError& e) {
    EXPECT_NE(std::string(e.what()).find("is a folder, expected a file"), std::string::npos)
        << e.what();
  }
  const std::filesystem::path empty = std::filesystem::temp_directory_path() / "exo_empty.eds";
  { std::ofstream(empty) << "\n  \n"; }
  try {
    IniFile::Read(empty);
    FAIL() << "no exception";
  } catch (const EdsError& e) {
    EXPECT_NE(std::string(e.what()).find("is empty"), std::string::npos) << e.what();
  }
  std::filesystem::remove(empty);
}

TEST(IniFileTest, ReadsTheTestSlaveEds) {
  const IniFile ini = IniFile::Read(testing_util::DataDir() / "canopen_slave.eds");
  const IniSection* s = ini.Find("1017");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->line, 192);
  ASSERT_NE(s->Find("DataType"), nullptr);
  EXPECT_EQ(s->Find("DataType")->value, "0x0006");
}

}  // namespace
}  // namespace exo::hil::canopen
