// The command-line tools' shared parsing (exo-bringup, exo-drive-emu, exo-sim, exo-controller):
// the argument cursor, interface lists, node lists and numbers,
// which must take the whole text or fail naming the option, never a silently shortened value.
#include "exo/hil/tool_support.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace exo::hil::tool {
namespace {

/// The message of the std::invalid_argument `f` throws ("" when it throws nothing).
template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ToolSupportTest, NodeListsTakeIdsAndRangesOnce) {
  EXPECT_EQ(ParseNodeList("1,2,5-7", "--nodes"), (std::vector<std::uint8_t>{1, 2, 5, 6, 7}));
  EXPECT_EQ(ParseNodeList("127", "--nodes"), (std::vector<std::uint8_t>{127}));
  for (const char* bad : {"", "0", "128", "1,", "3-1", "a", "1-2-3", "1000"}) {
    EXPECT_NE(ErrorOf([&] { ParseNodeList(bad, "--nodes"); }).find("--nodes: '"), std::string::npos)
        << "'" << bad << "'";
  }
  EXPECT_EQ(ErrorOf([] { ParseNodeList("1-3,2", "--nodes"); }), "--nodes: node 2 listed twice");
}

TEST(ToolSupportTest, InterfaceListsRefuseEmptyNames) {
  EXPECT_EQ(ParseInterfaceList("vcan0", "--can"), (std::vector<std::string>{"vcan0"}));
  EXPECT_EQ(ParseInterfaceList("vcan0,can1", "--can"), (std::vector<std::string>{"vcan0", "can1"}));
  for (const char* bad : {"", ",", "vcan0,", ",vcan0", "a,,b"}) {
    EXPECT_EQ(ErrorOf([&] { ParseInterfaceList(bad, "--can"); }),
              "--can: empty interface name in '" + std::string(bad) + "'")
        << "'" << bad << "'";
  }
}

TEST(ToolSupportTest, ArgCursorGivesOptionsAndValuesAndNamesAMissingValue) {
  std::string prog = "tool", can = "--can", iface = "vcan0", lock = "--lock-step", dur = "--hold";
  std::vector<char*> argv{prog.data(), can.data(), iface.data(), lock.data(), dur.data()};
  ArgCursor args(static_cast<int>(argv.size()), argv.data());
  ASSERT_TRUE(args.Next());
  EXPECT_EQ(args.Arg(), "--can");
  EXPECT_EQ(args.Value(), "vcan0");
  ASSERT_TRUE(args.Next());
  EXPECT_EQ(args.Arg(), "--lock-step");
  ASSERT_TRUE(args.Next());
  EXPECT_EQ(args.Arg(), "--hold");
  EXPECT_EQ(ErrorOf([&] { args.Value(); }), "--hold needs a value");
  EXPECT_FALSE(args.Next());
}

TEST(ToolSupportTest, IntegersMustBeWholeAndInRange) {
  EXPECT_EQ(ParseInteger("12500", "--cycle-us", 1, 255000), 12500U);
  EXPECT_EQ(ParseInteger("2310", "--fault CODE", 0, 0xFFFF, 16), 0x2310U);
  EXPECT_EQ(ParseInteger("ffff", "--fault CODE", 0, 0xFFFF, 16), 0xFFFFU);
  // std::stoul would have given 12 and 70000 -> 4464 after the cast to 16 bits.
  EXPECT_EQ(ErrorOf([] { ParseInteger("12.5", "--cycle-us", 1, 255000); }),
            "--cycle-us: '12.5' is not an integer in 1..255000");
  EXPECT_EQ(ErrorOf([] { ParseInteger("70000", "--heartbeat-timeout-ms", 0, 65535); }),
            "--heartbeat-timeout-ms: '70000' is not an integer in 0..65535");
  EXPECT_EQ(ErrorOf([] { ParseInteger("10000", "--fault CODE", 0, 0xFFFF, 16); }),
            "--fault CODE: '10000' is not a hex integer in 0..FFFF");
  for (const char* bad : {"", "-1", " 5", "5 ", "0x10", "99999999999999999999999"}) {
    EXPECT_NE(ErrorOf([&] { ParseInteger(bad, "--n", 0, 1000); }), "") << "'" << bad << "'";
  }
}

TEST(ToolSupportTest, NumbersMustBeWholeFiniteAndInRange) {
  EXPECT_DOUBLE_EQ(ParseNumber("0.5", "--hold", 0, 1e6), 0.5);
  EXPECT_DOUBLE_EQ(ParseNumber("2", "--duration", 0, 1e9), 2.0);
  EXPECT_EQ(ErrorOf([] { ParseNumber("1.5s", "--hold", 0, 10); }),
            "--hold: '1.5s' is not a number in 0..10");
  for (const char* bad : {"", "-1", "inf", "nan", "1e400", "11", "abc"}) {
    EXPECT_NE(ErrorOf([&] { ParseNumber(bad, "--hold", 0, 10); }), "") << "'" << bad << "'";
  }
}

}  // namespace
}  // namespace exo::hil::tool
