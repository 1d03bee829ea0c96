// The shared YAML configuration reader: every message has the shape "FILE:LINE: KEY: what was
// expected", values are checked as documented, and number formatting round-trips.
#include "exo/support/yaml_reader.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "config_error_message.hpp"
#include "exo/support/format.hpp"

namespace exo::support {
namespace {

using test::MessageOf;

YamlReader Read(const std::string& text) { return YamlReader::FromText(text, "test.yaml", "/cfg"); }

TEST(YamlReaderTest, FailNamesFileLineAndKey) {
  const YamlReader r = Read("a: 1\nb:\n  c: x\n");
  EXPECT_EQ(MessageOf([&] { r.Fail(r.root()["b"]["c"], "b.c", "expected z"); }),
            "test.yaml:3: b.c: expected z");
}

TEST(YamlReaderTest, SyntaxErrorNamesTheLine) {
  EXPECT_EQ(MessageOf([] { Read("a: 1\nb: [1, 2\n"); }).rfind("test.yaml:", 0), 0u);
  EXPECT_NE(MessageOf([] { Read("a: 1\nb: [1, 2\n"); }).find("(file): not valid YAML"),
            std::string::npos);
}

TEST(YamlReaderTest, MissingFileIsAnErrorNamingIt) {
  EXPECT_EQ(MessageOf([] { YamlReader::FromFile("/nonexistent/x.yaml"); }),
            "/nonexistent/x.yaml: (file): does not exist");
}

TEST(YamlReaderTest, FromFileResolvesPathsAgainstTheFilesFolder) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("exo_yaml_reader_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "c.yaml") << "map: can/bus_map.yaml\nabs: /etc/x\n"; }
  const YamlReader r = YamlReader::FromFile(dir / "c.yaml");
  EXPECT_EQ(r.Path(r.root()["map"], "map"), dir / "can/bus_map.yaml");
  EXPECT_EQ(r.Path(r.root()["abs"], "abs"), std::filesystem::path("/etc/x"));
  EXPECT_EQ(r.source(), (dir / "c.yaml").string());
  std::filesystem::remove_all(dir);
}

TEST(YamlReaderTest, UnknownKeyListsTheKnownOnes) {
  const YamlReader r = Read("physics:\n  sub_step: 1\n  frction: true\n");
  EXPECT_EQ(MessageOf([&] {
              r.CheckKeys(r.root()["physics"], "physics", {"sub_step", "friction"});
            }),
            "test.yaml:3: physics.frction: unknown key (expected one of: sub_step, friction)");
  EXPECT_EQ(MessageOf([&] { r.CheckKeys(r.root(), "", {"physics"}); }), "");
  EXPECT_EQ(
      MessageOf([&] { r.CheckKeys(r.root()["physics"]["sub_step"], "physics.sub_step", {"x"}); }),
      "test.yaml:2: physics.sub_step: expected a mapping");
}

TEST(YamlReaderTest, SectionCallsHandlersInFileOrderWithFullKeys) {
  const YamlReader r = Read("s:\n  b: 2\n  a: 1\n");
  std::string seen;
  const YamlReader::KeyHandlers handlers = {
      {"a", [&](const YAML::Node& n, const std::string& k) { seen += k + "=" + n.Scalar() + ";"; }},
      {"b",
       [&](const YAML::Node& n, const std::string& k) { seen += k + "=" + n.Scalar() + ";"; }}};
  r.Section(r.root()["s"], "s", handlers);
  EXPECT_EQ(seen, "s.b=2;s.a=1;");
  const YamlReader bad = Read("s:\n  c: 3\n");
  EXPECT_EQ(MessageOf([&] { bad.Section(bad.root()["s"], "s", handlers); }),
            "test.yaml:2: s.c: unknown key (expected one of: a, b)");
}

TEST(YamlReaderTest, RequiredNamesTheParentsLineWhenMissing) {
  const YamlReader r = Read("x: 1\nbas:\n  gain: 2\n");
  EXPECT_EQ(r.Required(r.root()["bas"], "bas", "gain", "a list").Scalar(), "2");
  EXPECT_EQ(MessageOf([&] { (void)r.Required(r.root()["bas"], "bas", "f_max", "a mapping"); }),
            "test.yaml:3: bas.f_max: missing (expected a mapping)");
}

TEST(YamlReaderTest, NumbersAreCheckedForTypeFinitenessAndRange) {
  const YamlReader r = Read("a: 2.5\nb: abc\nc: .inf\nd: [1]\ne: -1\n");
  const YAML::Node& n = r.root();
  EXPECT_EQ(r.Number(n["a"], "a"), 2.5);
  EXPECT_EQ(MessageOf([&] { (void)r.Number(n["b"], "b"); }),
            "test.yaml:2: b: expected a number, got 'abc'");
  EXPECT_EQ(MessageOf([&] { (void)r.Number(n["c"], "c"); }),
            "test.yaml:3: c: expected a finite number, got '.inf'");
  EXPECT_EQ(MessageOf([&] { (void)r.Number(n["d"], "d"); }),
            "test.yaml:4: d: expected a number, got a list");
  EXPECT_EQ(MessageOf([&] { (void)r.Number(n["a"], "a", 0.0, 1.0); }),
            "test.yaml:1: a: expected a number in [0, 1], got 2.5");
  EXPECT_EQ(MessageOf([&] { (void)r.Positive(n["e"], "e"); }),
            "test.yaml:5: e: expected a number > 0, got -1");
  EXPECT_EQ(MessageOf([&] { (void)r.NonNegative(n["e"], "e"); }),
            "test.yaml:5: e: expected a number >= 0, got -1");
}

TEST(YamlReaderTest, IntegersAcceptWholeNumbersOnlyAndCheckTheRange) {
  const YamlReader r = Read("a: 12\nb: 12.0\nc: 12.5\nd: 0x10\ne: 300\nf: 1e30\n");
  const YAML::Node& n = r.root();
  EXPECT_EQ(r.Integer(n["a"], "a", 0, 100), 12);
  EXPECT_EQ(r.Integer(n["b"], "b", 0, 100), 12);
  EXPECT_EQ(r.Integer(n["d"], "d", 0, 100), 16);  // YAML 1.2 core schema hex
  EXPECT_EQ(MessageOf([&] { (void)r.Integer(n["c"], "c", 0, 100); }),
            "test.yaml:3: c: expected an integer in [0, 100], got '12.5'");
  EXPECT_EQ(MessageOf([&] { (void)r.Integer(n["e"], "e", 0, 255); }),
            "test.yaml:5: e: expected an integer in [0, 255], got 300");
  EXPECT_EQ(MessageOf([&] { (void)r.Integer(n["f"], "f", 0, 255); }),
            "test.yaml:6: f: expected an integer in [0, 255], got '1e30'");
}

TEST(YamlReaderTest, BoolsStringsAndPaths) {
  const YamlReader r = Read("a: true\nb: maybe\nc: ''\nd: text\ne: [1]\n");
  const YAML::Node& n = r.root();
  EXPECT_TRUE(r.Bool(n["a"], "a"));
  EXPECT_EQ(MessageOf([&] { (void)r.Bool(n["b"], "b"); }),
            "test.yaml:2: b: expected true or false, got 'maybe'");
  EXPECT_EQ(r.String(n["c"], "c"), "");
  EXPECT_EQ(MessageOf([&] { (void)r.NonEmptyString(n["c"], "c"); }),
            "test.yaml:3: c: expected a non-empty string, got ''");
  EXPECT_EQ(MessageOf([&] { (void)r.String(n["e"], "e"); }),
            "test.yaml:5: e: expected a string, got a list");
  EXPECT_EQ(MessageOf([&] { (void)r.Path(n["c"], "c"); }),
            "test.yaml:3: c: expected a path, got an empty string");
  EXPECT_EQ(r.Path(n["d"], "d"), std::filesystem::path("/cfg/text"));
}

TEST(YamlReaderTest, NumberListsCheckLengthAndEachEntry) {
  const YamlReader r = Read("a: [1, 2, 3]\nb: [1, 2]\nc: [1, x, 3]\nd: 4\n");
  const YAML::Node& n = r.root();
  EXPECT_EQ(r.Numbers(n["a"], "a", 3), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(MessageOf([&] { (void)r.Numbers(n["b"], "b", 3, "x y z in m"); }),
            "test.yaml:2: b: expected a list of 3 numbers (x y z in m), got 2 entries");
  EXPECT_EQ(MessageOf([&] { (void)r.Numbers(n["c"], "c", 3); }),
            "test.yaml:3: c[1]: expected a number, got 'x'");
  EXPECT_EQ(MessageOf([&] { (void)r.Numbers(n["d"], "d", 3); }),
            "test.yaml:4: d: expected a list of 3 numbers, got '4'");
}

TEST(YamlReaderTest, TopLevelSectionsAndStoringHandlers) {
  const YamlReader r = Read("safety:\n  margin: 0.25\n  cycles: 7\nempty:\n");
  EXPECT_TRUE(r.TopLevel("empty").IsNull());
  EXPECT_TRUE(r.TopLevel("absent").IsNull());
  double margin = 0.0;
  int cycles = 0;
  r.Section(r.TopLevel("safety"), "safety",
            {{"margin", r.NumberInto(margin)}, {"cycles", r.IntegerInto(cycles, 1, 10)}});
  EXPECT_EQ(margin, 0.25);
  EXPECT_EQ(cycles, 7);
  EXPECT_EQ(MessageOf([&] {
              r.Section(
                  r.TopLevel("safety"), "safety",
                  {{"margin", r.NumberInto(margin)}, {"cycles", r.IntegerInto(cycles, 1, 5)}});
            }),
            "test.yaml:3: safety.cycles: expected an integer in [1, 5], got 7");
  const YamlReader list = Read("- 1\n- 2\n");
  EXPECT_EQ(MessageOf([&] { (void)list.TopLevel("x"); }),
            "test.yaml:1: (file): expected a mapping");
}

TEST(FormatNumberTest, ShortestTextThatReadsBackExactly) {
  EXPECT_EQ(FormatNumber(0.1), "0.1");
  EXPECT_EQ(FormatNumber(250.0), "250");
  EXPECT_EQ(FormatNumber(2.5e-5), "2.5e-05");
  EXPECT_EQ(FormatNumber(-0.0), "-0");
  EXPECT_EQ(FormatNumber(std::numeric_limits<double>::infinity()), "inf");
  // Round trip on values without a short decimal form (strtod is the independent reader).
  for (const double v : {1.0 / 3.0, 2.0 / 7.0 * 1e-300, 123456.789e10}) {
    EXPECT_EQ(std::strtod(FormatNumber(v).c_str(), nullptr), v) << FormatNumber(v);
  }
}

TEST(YamlReaderTest, FindGivesTheNodeOfADottedKeyForItsLine) {
  const YamlReader r = Read(
      "safety:\n  wall_margin_rad: 100\n  torque_limit_nm: [1, 2, 3]\n"
      "fcm:\n  f_mc_c:\n    ua: [10, 11]\nall: 5\n");
  EXPECT_EQ(r.Find("safety.wall_margin_rad").Mark().line, 1);
  EXPECT_EQ(r.Find("safety.torque_limit_nm[2 SH1]").as<int>(), 3);
  EXPECT_EQ(r.Find("fcm.f_mc_c.ua[1]").as<int>(), 11);
  // A scalar given for a whole list is its every entry; a missing key gives the deepest node.
  EXPECT_EQ(r.Find("all[4 EL1]").as<int>(), 5);
  EXPECT_EQ(r.Find("safety.missing").Mark().line, r.root()["safety"].Mark().line);
  EXPECT_EQ(MessageOf([&] {
              r.Fail(r.Find("safety.wall_margin_rad"), "safety.wall_margin_rad", "expected x");
            }),
            "test.yaml:2: safety.wall_margin_rad: expected x");
}

TEST(YamlReaderTest, FindLeavesTheDocumentAsItWas) {
  // YAML::Node's operator= writes through to the node it refers to: Find must not use it.
  const YamlReader r = Read("a:\n  b: [1, 2]\nc: 3\n");
  (void)r.Find("a.b[1]");
  (void)r.Find("c");
  EXPECT_EQ(r.root()["a"]["b"][0].as<int>(), 1);
  EXPECT_EQ(r.root()["c"].as<int>(), 3);
  EXPECT_TRUE(r.root()["a"].IsMap());
}

}  // namespace
}  // namespace exo::support
