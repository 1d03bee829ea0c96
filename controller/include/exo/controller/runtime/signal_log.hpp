#pragma once
/// @file
/// The per-cycle signal log (docs/controller.md, "Signal log"): one CSV row per control cycle
/// with the cycle, the time, q, qd, qdd, the three interaction wrenches the law saw, every
/// gain and torque term of ControlTerms, the torque the supervisor let through, the supervisor's
/// state and what arrived on the bus.
///
/// Real-time side: Push() copies one fixed-size record into a preallocated single-producer /
/// single-consumer ring (noexcept, no allocation, no I/O); when the ring is full the record is
/// dropped and counted. A writer thread formats and writes the rows. Close() (or the destructor)
/// drains the ring and closes the file.

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "exo/controller/law/control_law.hpp"
#include "exo/controller/safety/fault_log.hpp"

namespace exo::controller {

/// One row of the log.
struct SignalRecord {
  std::uint64_t cycle = 0;
  double t_s = 0.0;    ///< cycle x T [s] (simulated time in lock-step, run time in real time)
  ControlInput input;  ///< q, qd, qdd, the wrenches (tared, filtered) the law was given
  ControlTerms terms;  ///< everything the law computed
  JointVector tau_out = JointVector::Zero();  ///< what went to the drives [N m]
  SupervisorState state = SupervisorState::kDisabled;
  FaultKind cause = FaultKind::kNone;
  std::uint8_t signal_status = 0;  ///< SignalStatus as a number (0 taring, 1 ready, 2 refused)
  std::uint16_t drives_fresh = 0;  ///< bit j: TPDO1 of joint j arrived this cycle
  std::uint8_t sensors_fresh = 0;  ///< bit c: a reading of cuff c arrived this cycle
};

/// See the file comment. Not copyable.
class SignalLog {
 public:
  /// Opens `path` for writing and writes the header line; starts the writer thread.
  /// @param capacity records the ring holds (>= 16)
  /// @throws std::runtime_error naming the path when it cannot be opened
  SignalLog(const std::filesystem::path& path, std::size_t capacity);
  ~SignalLog();
  SignalLog(const SignalLog&) = delete;
  SignalLog& operator=(const SignalLog&) = delete;

  /// Real time: enqueues a copy of `r`; false (and counted) when the ring is full.
  bool Push(const SignalRecord& r) noexcept;
  /// Writes what is queued, stops the thread, closes the file. Idempotent.
  void Close() noexcept;

  [[nodiscard]] std::uint64_t written() const noexcept { return written_.load(); }
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_.load(); }
  [[nodiscard]] bool write_error() const noexcept { return write_error_.load(); }

  /// The column names, comma separated (the header line without the newline).
  static std::string Header();

 private:
  void Run() noexcept;
  void WriteRow(const SignalRecord& r) noexcept;

  std::FILE* file_ = nullptr;
  std::vector<SignalRecord> ring_;
  std::atomic<std::size_t> head_{0};  // next to write (producer)
  std::atomic<std::size_t> tail_{0};  // next to read (consumer)
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<bool> write_error_{false};
  std::thread thread_;
};

}  // namespace exo::controller
