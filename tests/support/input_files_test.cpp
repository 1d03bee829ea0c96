// Reading an input file and checking an output path (docs/architecture.md "Bad input"): every
// refusal names the file and says what is wrong; nothing is created by a check.
#include "exo/support/input_files.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "config_error_message.hpp"
#include "exo/support/config_error.hpp"
#include "exo/support/yaml_reader.hpp"
#include "scratch_dir.hpp"

namespace exo::support {
namespace {

using test::MessageOf;

std::filesystem::path Write(const std::string& name, const std::string& text) {
  std::filesystem::path p = test::ScratchDir() / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

TEST(InputFilesTest, ReadsAWholeFileAsItIs) {
  const std::filesystem::path p = Write("a.txt", "line 1\nline 2\n\x01");
  EXPECT_EQ(ReadInputFile(p), "line 1\nline 2\n\x01");
}

TEST(InputFilesTest, AMissingFileIsNamed) {
  const std::filesystem::path p = test::ScratchDir() / "none.yaml";
  EXPECT_EQ(MessageOf([&] { (void)ReadInputFile(p); }), p.string() + ": (file): does not exist");
}

TEST(InputFilesTest, AFolderIsNotAnEmptyFile) {
  // Before 2026-12-24 an ifstream opened a folder and read nothing: a sim.yaml folder gave the
  // defaults, other loaders "basic_filebuf::underflow ... Is a directory" without the name.
  const std::filesystem::path dir = test::ScratchDir();
  EXPECT_EQ(MessageOf([&] { (void)ReadInputFile(dir); }),
            dir.string() + ": (file): is a folder, expected a file");
  EXPECT_EQ(MessageOf([&] { (void)YamlReader::FromFile(dir); }),
            dir.string() + ": (file): is a folder, expected a file");
}

TEST(InputFilesTest, AnEmptyFileIsRefusedUnlessAllowed) {
  const std::filesystem::path p = Write("empty.yaml", " \n\t\n");
  EXPECT_EQ(MessageOf([&] { (void)ReadInputFile(p, "a bus map"); }),
            p.string() + ": (file): is empty, expected a bus map");
  EXPECT_EQ(ReadInputFile(p, "a log", EmptyFile::kAllow), " \n\t\n");
}

TEST(InputFilesTest, AYamlFileOfCommentsOnlyIsEmpty) {
  const std::filesystem::path empty = Write("e.yaml", "");
  EXPECT_EQ(MessageOf([&] { (void)YamlReader::FromFile(empty); }),
            empty.string() + ": (file): is empty, expected a YAML mapping");
  const std::filesystem::path comments = Write("c.yaml", "# nothing\n# at all\n");
  EXPECT_EQ(MessageOf([&] { (void)YamlReader::FromFile(comments); }),
            comments.string() + ": (file): holds no YAML content, expected a mapping");
}

TEST(InputFilesTest, AnOutputPathIsCheckedWithoutCreatingIt) {
  const std::filesystem::path p = test::ScratchDir() / "out.csv";
  EXPECT_NO_THROW(CheckOutputFile(p, "--log"));
  EXPECT_FALSE(std::filesystem::exists(p));
  const std::filesystem::path existing = Write("old.csv", "x");
  EXPECT_NO_THROW(CheckOutputFile(existing, "--log"));
  EXPECT_NO_THROW(CheckOutputFile("relative-in-cwd.csv", "--log"));
}

TEST(InputFilesTest, AnOutputPathInAMissingFolderOrOnAFolderIsRefused) {
  EXPECT_EQ(MessageOf([] { CheckOutputFile("/nonexistent/x.csv", "--log-truth"); }),
            "--log-truth: /nonexistent/x.csv: the folder /nonexistent does not exist");
  const std::filesystem::path dir = test::ScratchDir();
  EXPECT_EQ(MessageOf([&] { CheckOutputFile(dir, "--log-bus"); }),
            "--log-bus: " + dir.string() + ": is a folder, expected a file path");
  const std::filesystem::path file = Write("f", "x");
  EXPECT_EQ(MessageOf([&] { CheckOutputFile(file / "x.csv", "--log"); }),
            "--log: " + (file / "x.csv").string() + ": " + file.string() + " is not a folder");
  EXPECT_EQ(MessageOf([] { CheckOutputFile("", "--log"); }),
            "--log: expected a file path, got an empty one");
}

}  // namespace
}  // namespace exo::support
