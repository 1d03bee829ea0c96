// SignalLog: the cycle thread (here the test's own) pushes records into the ring while the
// writer thread drains it into the file, round the ring many times. The rows come out in the
// order pushed, one per accepted record, and what the full ring refused is counted. These tests
// carry the ctest label `threads`: scripts/test --sanitize thread runs them under ThreadSanitizer
// (docs/sanitizers.md).
#include "exo/controller/runtime/signal_log.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "scratch_dir.hpp"

namespace exo::controller {
namespace {

SignalRecord Record(std::uint64_t cycle) {
  SignalRecord r;
  r.cycle = cycle;
  r.t_s = static_cast<double>(cycle) * 1e-3;
  r.tau_out = JointVector::Constant(static_cast<double>(cycle % 100));
  r.state = SupervisorState::kRunning;
  return r;
}

// The file's header lines, then the first column (the cycle) of every row.
struct LogFile {
  std::vector<std::string> header;
  std::vector<std::uint64_t> cycles;
};

LogFile Read(const std::filesystem::path& path) {
  LogFile f;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (f.header.size() < 2) {
      f.header.push_back(line);
    } else {
      f.cycles.push_back(std::stoull(line.substr(0, line.find(','))));
    }
  }
  return f;
}

TEST(SignalLogTest, WritesEveryRecordInOrderWhileTheWriterDrainsConcurrently) {
  const std::filesystem::path path = ::exo::test::ScratchDir() / "signals.csv";
  constexpr std::uint64_t kRecords = 5'000;
  std::uint64_t refused = 0;
  {
    SignalLog log(path, 64);
    for (std::uint64_t i = 0; i < kRecords; ++i) {
      while (!log.Push(Record(i))) {
        ++refused;
        std::this_thread::yield();
      }
    }
    log.Close();
    EXPECT_EQ(log.written(), kRecords);
    EXPECT_EQ(log.dropped(), refused);
    EXPECT_FALSE(log.write_error());
  }
  // The ring (64 records) went round many times while the writer drained it.
  const LogFile f = Read(path);
  ASSERT_EQ(f.header.size(), 2U);
  EXPECT_EQ(f.header[1], SignalLog::Header());
  ASSERT_EQ(f.cycles.size(), kRecords);
  for (std::uint64_t i = 0; i < kRecords; ++i) ASSERT_EQ(f.cycles[i], i) << "row " << i;
}

TEST(SignalLogTest, AFullRingDropsAndCountsWithoutWaiting) {
  const std::filesystem::path path = ::exo::test::ScratchDir() / "signals.csv";
  constexpr std::uint64_t kRecords = 20'000;
  SignalLog log(path, 16);
  std::uint64_t accepted = 0;
  for (std::uint64_t i = 0; i < kRecords; ++i) accepted += log.Push(Record(i)) ? 1 : 0;
  log.Close();
  EXPECT_EQ(log.written(), accepted);
  EXPECT_EQ(log.written() + log.dropped(), kRecords);
  EXPECT_GT(log.dropped(), 0U);  // 20 000 pushes without a pause outrun the writer
  const LogFile f = Read(path);
  ASSERT_EQ(f.cycles.size(), accepted);
  for (std::size_t i = 1; i < f.cycles.size(); ++i) ASSERT_LT(f.cycles[i - 1], f.cycles[i]);
}

TEST(SignalLogTest, CloseWritesWhatIsQueuedAndIsIdempotent) {
  const std::filesystem::path path = ::exo::test::ScratchDir() / "signals.csv";
  SignalLog log(path, 16);
  for (std::uint64_t i = 0; i < 10; ++i) ASSERT_TRUE(log.Push(Record(i)));
  log.Close();
  log.Close();
  EXPECT_EQ(log.written(), 10U);
  EXPECT_EQ(Read(path).cycles.size(), 10U);
}

TEST(SignalLogTest, AnUnwritablePathIsRefusedNamingIt) {
  const std::filesystem::path path = ::exo::test::ScratchDir() / "no-such-folder" / "signals.csv";
  try {
    SignalLog log(path, 16);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace exo::controller
