// The command-line conventions every tool shares (exo::cli, on CLI11): the value parsers, which
// must take the whole text or fail naming the option, never a silently shortened value; the
// validators and options built on them; the messages and exit statuses of bad usage and --help.
#include "exo/cli/tool_options.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace exo::cli {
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

TEST(ToolOptionsTest, NodeListsTakeIdsAndRangesOnce) {
  EXPECT_EQ(ParseNodeList("1,2,5-7", "--nodes"), (std::vector<std::uint8_t>{1, 2, 5, 6, 7}));
  EXPECT_EQ(ParseNodeList("127", "--nodes"), (std::vector<std::uint8_t>{127}));
  for (const char* bad : {"", "0", "128", "1,", "3-1", "a", "1-2-3", "1000"}) {
    EXPECT_NE(ErrorOf([&] { ParseNodeList(bad, "--nodes"); }).find("--nodes: '"), std::string::npos)
        << "'" << bad << "'";
  }
  EXPECT_EQ(ErrorOf([] { ParseNodeList("1-3,2", "--nodes"); }), "--nodes: node 2 listed twice");
  // Without an option name: the validator's text, to which CLI11 adds the name.
  EXPECT_EQ(ErrorOf([] { ParseNodeList("1-3,2", ""); }), "node 2 listed twice");
}

TEST(ToolOptionsTest, InterfaceListsRefuseEmptyNames) {
  EXPECT_EQ(ParseInterfaceList("vcan0", "--can"), (std::vector<std::string>{"vcan0"}));
  EXPECT_EQ(ParseInterfaceList("vcan0,can1", "--can"), (std::vector<std::string>{"vcan0", "can1"}));
  for (const char* bad : {"", ",", "vcan0,", ",vcan0", "a,,b"}) {
    EXPECT_EQ(ErrorOf([&] { ParseInterfaceList(bad, "--can"); }),
              "--can: empty interface name in '" + std::string(bad) + "'")
        << "'" << bad << "'";
  }
}

TEST(ToolOptionsTest, IntegersMustBeWholeAndInRange) {
  EXPECT_EQ(ParseInteger("12500", "--cycle-us", 1, 255000), 12500);
  EXPECT_EQ(ParseInteger("2310", "--fault CODE", 0, 0xFFFF, 16), 0x2310);
  EXPECT_EQ(ParseInteger("ffff", "--fault CODE", 0, 0xFFFF, 16), 0xFFFF);
  EXPECT_EQ(ParseInteger("-5", "--subject", -10, 10), -5);
  EXPECT_EQ(ParseInteger("9223372036854775807", "--seed", 0, INT64_MAX), INT64_MAX);
  EXPECT_EQ(ParseInteger("-9223372036854775808", "--n", INT64_MIN, 0), INT64_MIN);
  // Base 0: C's prefixes.
  EXPECT_EQ(ParseInteger("0xF0", "--sensor-ids", 1, 0x7FF, 0), 0xF0);
  EXPECT_EQ(ParseInteger("010", "--sensor-ids", 1, 0x7FF, 0), 8);
  EXPECT_EQ(ParseInteger("240", "--sensor-ids", 1, 0x7FF, 0), 240);
  EXPECT_EQ(ParseInteger("0", "--answers", 0, 10, 0), 0);
  // std::stoul would have given 12 and 70000 -> 4464 after the cast to 16 bits.
  EXPECT_EQ(ErrorOf([] { ParseInteger("12.5", "--cycle-us", 1, 255000); }),
            "--cycle-us: '12.5' is not an integer in 1..255000");
  EXPECT_EQ(ErrorOf([] { ParseInteger("70000", "--heartbeat-timeout-ms", 0, 65535); }),
            "--heartbeat-timeout-ms: '70000' is not an integer in 0..65535");
  EXPECT_EQ(ErrorOf([] { ParseInteger("10000", "--fault CODE", 0, 0xFFFF, 16); }),
            "--fault CODE: '10000' is not a hex integer in 0..FFFF");
  for (const char* bad : {"", "-1", "-", " 5", "5 ", "+5", "0x10", "--5", "99999999999999999999999",
                          "9223372036854775808"}) {
    EXPECT_NE(ErrorOf([&] { ParseInteger(bad, "--n", 0, INT64_MAX); }), "") << "'" << bad << "'";
  }
  for (const char* bad : {"0x", "0x-5", "09", "0x800", "-0x1"}) {
    EXPECT_NE(ErrorOf([&] { ParseInteger(bad, "--n", 0, 0x7FF, 0); }), "") << "'" << bad << "'";
  }
}

TEST(ToolOptionsTest, NumbersMustBeWholeFiniteAndInRange) {
  EXPECT_DOUBLE_EQ(ParseNumber("0.5", "--hold", 0, 1e6), 0.5);
  EXPECT_DOUBLE_EQ(ParseNumber("2", "--duration", 0, 1e9), 2.0);
  EXPECT_EQ(ErrorOf([] { ParseNumber("1.5s", "--hold", 0, 10); }),
            "--hold: '1.5s' is not a number in 0..10");
  for (const char* bad : {"", "-1", "inf", "nan", "1e400", "11", "abc"}) {
    EXPECT_NE(ErrorOf([&] { ParseNumber(bad, "--hold", 0, 10); }), "") << "'" << bad << "'";
  }
}

/// A tool's options as in exo-bringup / exo-controller, and the parse of `args` into them.
struct Bench {
  std::string can;
  std::vector<std::string> ifaces;
  std::vector<std::uint8_t> nodes;
  std::uint16_t heartbeat_ms = 300;
  std::uint32_t cycle_us = 12500;
  long sensor = 0;
  double hold_s = 0.5;
  double duration_s = -1;
  std::uint64_t cycles = 0;
  std::string scheduling = "batch";
  std::vector<std::string> faults;
  std::unique_ptr<CLI::App> app = MakeApp(ToolText{
      .name = "exo-bench",
      .synopsis = "exo-bench --can IFACE [--nodes LIST] [--duration S | --cycles N]",
      .description = "A bench tool.",
      .footer = "exit status: 0 done; 2 bad usage.",
  });

  Bench() {
    app->add_option("--can", can, "SocketCAN interface")->type_name("IFACE")->required();
    AddInterfaceList(*app, "--ifaces", ifaces, "interfaces");
    AddNodeList(*app, "--nodes", nodes, "only these drives");
    app->add_option("--heartbeat-timeout-ms", heartbeat_ms, "heartbeat loss time")
        ->type_name("N")
        ->transform(IntegerIn(0, 0xFFFF));
    app->add_option("--cycle-us", cycle_us, "cycle")
        ->type_name("N")
        ->transform(IntegerIn(1, 255000));
    app->add_option("--sensor", sensor, "sensor id")
        ->type_name("ID")
        ->transform(IntegerIn(1, 0x7FF, 0));
    app->add_option("--hold", hold_s, "hold")->type_name("S")->transform(NumberIn(0, 1e6));
    CLI::Option* d = app->add_option("--duration", duration_s, "duration")
                         ->type_name("S")
                         ->transform(NumberIn(1e-6, 1e9));
    CLI::Option* c = app->add_option("--cycles", cycles, "cycles")
                         ->type_name("N")
                         ->transform(IntegerIn(1, 1'000'000'000'000));
    d->excludes(c);
    app->add_option("--scheduling", scheduling, "policy")
        ->type_name("P")
        ->check(OneOf({"batch", "normal"}));
    Repeatable(app->add_option("--fault", faults, "a fault (repeatable)"))->type_name("SPEC");
  }

  /// Parses `args` (after the program name). @returns "" or the usage message.
  std::string Run(std::vector<std::string> args) {
    args.insert(args.begin(), "exo-bench");
    std::vector<const char*> argv;
    argv.reserve(args.size());
    for (const std::string& a : args) argv.push_back(a.c_str());
    try {
      app->parse(static_cast<int>(argv.size()), argv.data());
    } catch (const CLI::ParseError& e) {
      return UsageMessage(*app, e);
    }
    return "";
  }
};

TEST(ToolOptionsTest, ABadNodeListNamesTheOption) {
  Bench b;
  EXPECT_EQ(b.Run({"--can", "vcan0", "--nodes", "0"}),
            "--nodes: '0' is not a node id 1..127 or a range like 5-9");
  Bench b2;
  EXPECT_EQ(b2.Run({"--can", "vcan0", "--nodes", "1,5-7"}), "");
  EXPECT_EQ(b2.nodes, (std::vector<std::uint8_t>{1, 5, 6, 7}));
  Bench b3;
  EXPECT_EQ(b3.Run({"--can", "vcan0", "--ifaces", "vcan0,"}),
            "--ifaces: empty interface name in 'vcan0,'");
}

TEST(ToolOptionsTest, AnOutOfRangeIntegerIsRefusedWithItsRange) {
  Bench b;
  EXPECT_EQ(b.Run({"--can", "vcan0", "--heartbeat-timeout-ms", "70000"}),
            "--heartbeat-timeout-ms: '70000' is not an integer in 0..65535");
  Bench b2;
  EXPECT_EQ(b2.Run({"--can", "vcan0", "--cycle-us", "12.5"}),
            "--cycle-us: '12.5' is not an integer in 1..255000");
  Bench b3;
  EXPECT_EQ(b3.Run({"--can", "vcan0", "--hold", "-1"}), "--hold: '-1' is not a number in 0..1e+06");
  EXPECT_EQ(b3.heartbeat_ms, 300U);  // defaults stay
}

TEST(ToolOptionsTest, ValuesAreReadAsTheValidatorReadThem) {
  Bench b;
  // CLI11's own conversion would read "012" as octal and "0.1" through long double.
  EXPECT_EQ(b.Run({"--can", "vcan0", "--cycle-us", "012", "--sensor", "0xF0", "--hold", "0.1",
                   "--cycles", "1000000000000", "--heartbeat-timeout-ms", "65535"}),
            "");
  EXPECT_EQ(b.cycle_us, 12U);
  EXPECT_EQ(b.sensor, 0xF0);
  EXPECT_EQ(b.hold_s, 0.1);
  EXPECT_EQ(b.cycles, 1'000'000'000'000U);
  EXPECT_EQ(b.heartbeat_ms, 65535U);
  Bench b2;
  EXPECT_EQ(b2.Run({"--can", "vcan0", "--sensor", "010"}), "");
  EXPECT_EQ(b2.sensor, 8);
}

TEST(ToolOptionsTest, UsageErrorsSayWhatIsWrongInTheProjectsWords) {
  EXPECT_EQ(Bench().Run({}), "--can IFACE is required");
  EXPECT_EQ(Bench().Run({"--can", "vcan0", "--hold"}), "--hold needs a value");
  EXPECT_EQ(Bench().Run({"--can", "vcan0", "--holt", "1"}), "unknown option '--holt'");
  EXPECT_EQ(Bench().Run({"--can", "vcan0", "extra"}), "unexpected argument 'extra'");
  EXPECT_EQ(Bench().Run({"--can", "vcan0", "--scheduling", "fifo"}),
            "--scheduling: expected batch or normal, got 'fifo'");
  const std::string both = Bench().Run({"--can", "vcan0", "--duration", "1", "--cycles", "5"});
  EXPECT_NE(both.find("--duration"), std::string::npos) << both;
  EXPECT_NE(both.find("excludes"), std::string::npos) << both;
}

TEST(ToolOptionsTest, TheLastValueWinsAndARepeatableOptionKeepsAll) {
  Bench b;
  EXPECT_EQ(b.Run({"--can", "vcan0", "--can", "vcan1", "--fault", "a", "--fault", "b", "--hold",
                   "1", "--hold", "2"}),
            "");
  EXPECT_EQ(b.can, "vcan1");
  EXPECT_EQ(b.faults, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(b.hold_s, 2.0);
  // One value per --fault: a second word is not taken as a second fault.
  EXPECT_EQ(Bench().Run({"--can", "vcan0", "--fault", "a", "b"}), "unexpected argument 'b'");
}

TEST(ToolOptionsTest, HelpExitsZeroAndBadUsageExitsWithTheToolsStatus) {
  Bench help;
  const std::vector<const char*> help_argv{"exo-bench", "--help"};
  testing::internal::CaptureStdout();
  EXPECT_EQ(Parse(*help.app, 2, help_argv.data()), std::optional<int>(0));
  const std::string text = testing::internal::GetCapturedStdout();
  EXPECT_EQ(text.rfind("usage: exo-bench --can IFACE [--nodes LIST]", 0), 0U) << text;
  EXPECT_NE(text.find("\nA bench tool.\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\noptions:\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  --nodes LIST"), std::string::npos) << text;
  ASSERT_NE(text.find("  -h, --help"), std::string::npos) << text;
  EXPECT_GT(text.find("  -h, --help"), text.find("  --nodes LIST")) << text;  // last
  EXPECT_NE(text.find("exit status: 0 done; 2 bad usage."), std::string::npos) << text;

  Bench bad;
  const std::vector<const char*> bad_argv{"exo-bench", "--can", "vcan0", "--nodes", "200"};
  testing::internal::CaptureStderr();
  EXPECT_EQ(Parse(*bad.app, 5, bad_argv.data()), std::optional<int>(2));
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err.rfind("exo-bench: --nodes: '200' is not a node id 1..127", 0), 0U) << err;
  EXPECT_NE(err.find("\nusage: exo-bench --can IFACE"), std::string::npos) << err;

  Bench other;
  const std::vector<const char*> other_argv{"exo-bench"};
  testing::internal::CaptureStderr();
  EXPECT_EQ(Parse(*other.app, 1, other_argv.data(), 64), std::optional<int>(64));
  (void)testing::internal::GetCapturedStderr();

  Bench good;
  const std::vector<const char*> good_argv{"exo-bench", "--can", "vcan0"};
  EXPECT_EQ(Parse(*good.app, 3, good_argv.data()), std::nullopt);
  EXPECT_EQ(good.can, "vcan0");
}

}  // namespace
}  // namespace exo::cli
