#pragma once
/// @file
/// Reading and writing the text log format of can-utils' `candump -l` / `candump -L`, which is
/// also what `canplayer` replays. One record per line:
///
///     (1436509052.249713) vcan0 123#11223344      classic, 11-bit id (3 hex digits)
///     (1436509052.249713) vcan0 12345678#DEAD     classic, 29-bit id (8 hex digits)
///     (1436509052.249713) vcan0 123#R             remote frame, DLC 0
///     (1436509052.249713) vcan0 123#R4            remote frame, DLC 4
///     (1436509052.249713) vcan0 123##1112233      CAN FD: '#', flags nibble (BRS=1, ESI=2), data
///     (1436509052.249713) vcan0 20000040#0000000000000000   error frame (CAN_ERR_FLAG in id)
///
/// The reader takes the flags nibble's bit 2 (CANFD_FDF, which newer kernels set on every FD frame
/// and candump then prints, e.g. `123##5...`) and drops it: CanFrame::fd says the same.
/// Data bytes are uppercase hex pairs (the reader also takes lowercase and the '.' separators
/// can-utils' parser accepts). The timestamp has six decimals (microseconds). The error-frame id
/// is printed with its 0x20000000 flag as 8 hex digits, exactly as candump does; for a classic
/// frame with DLC > 8 the newer can-utils suffix `_<dlc>` is read and ignored (len stays 8).
///
/// Writing never loses a frame: every CanFrame that is Valid() has a line. Reading reports each
/// corrupt line with its line number and reason, and either throws (strict) or counts and skips.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iosfwd>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "exo/hil/can_frame.hpp"

namespace exo::hil {

/// One line of a candump log.
struct CandumpRecord {
  std::int64_t stamp_us = 0;  ///< receive time [us since the Unix epoch]
  std::string iface;          ///< interface name, e.g. "vcan0"
  CanFrame frame;
  friend bool operator==(const CandumpRecord&, const CandumpRecord&) = default;
};

/// Longest `ID#DATA` text of one frame [characters]: 8 id digits, "##", the flags nibble and 64
/// data bytes.
inline constexpr std::size_t kCandumpFrameTextMax = 8 + 2 + 1 + 2 * kCanFdMaxDlen;

/// Formats a whole line `(sec.usec) iface ID#DATA` (no newline) into `out` without allocating.
/// @returns the characters written, or 0 when `out` is too short for the line.
std::size_t FormatCandumpLine(std::int64_t stamp_us, std::string_view iface, const CanFrame& frame,
                              std::span<char> out) noexcept;

/// Formats the `ID#DATA` part of a line (can-utils' "compact frame" text), no newline. Of a
/// frame that is not Valid() with a len above 64, the 64 bytes it holds are printed.
std::string FormatCanFrame(const CanFrame& frame);
/// Formats a whole line without the newline: `(sec.usec) iface ID#DATA`.
std::string FormatCandumpLine(const CandumpRecord& record);

/// Parses the `ID#DATA` part. @returns an empty string on success, else the reason
/// (e.g. "odd number of hex digits in data"). Never throws.
std::string ParseCanFrame(std::string_view text, CanFrame& out);
/// Parses one whole line. @returns an empty string on success, else the reason. Never throws.
std::string ParseCandumpLine(std::string_view line, CandumpRecord& out);

/// A corrupt line met while reading.
struct CandumpError {
  std::size_t line = 0;  ///< 1-based line number
  std::string reason;    ///< what was wrong
  std::string text;      ///< the line as read
};

/// The result of reading a whole log.
struct CandumpLog {
  std::vector<CandumpRecord> records;
  std::vector<CandumpError> errors;  ///< corrupt lines, skipped (empty in strict mode)
};

/// Thrown by strict reads: what() is "<file>:<line>: <reason>: '<text>'".
class CandumpParseError : public std::runtime_error {
 public:
  CandumpParseError(const std::string& source, const CandumpError& e);
  [[nodiscard]] const CandumpError& error() const noexcept { return error_; }

 private:
  CandumpError error_;
};

/// How a reader treats a corrupt line.
enum class CorruptLine : std::uint8_t {
  kThrow,  ///< throw CandumpParseError at the first one
  kSkip,   ///< record it in CandumpLog::errors and go on
};

/// Reads a log from a stream. Blank lines and lines starting with '#' are ignored.
/// @param source name used in error messages (file name, "<stdin>").
CandumpLog ReadCandumpLog(std::istream& in, const std::string& source,
                          CorruptLine policy = CorruptLine::kThrow);
/// Reads a log file; throws std::runtime_error naming the file if it cannot be opened.
CandumpLog ReadCandumpLog(const std::filesystem::path& path,
                          CorruptLine policy = CorruptLine::kThrow);

/// Writes records as `candump -l` lines, one per call, flushed on Flush() and on destruction.
class CandumpWriter {
 public:
  /// Opens (truncates) `path`; throws std::runtime_error naming the file on failure.
  explicit CandumpWriter(const std::filesystem::path& path);
  CandumpWriter(const CandumpWriter&) = delete;
  CandumpWriter& operator=(const CandumpWriter&) = delete;
  ~CandumpWriter();

  /// Appends one line. Not real-time safe (formats into a string and writes to a file).
  /// Throws std::runtime_error naming the file when the file cannot take it (e.g. disk full).
  void Write(const CandumpRecord& record);
  /// Appends one line for `frame` received on `iface` at `stamp_us`.
  void Write(std::int64_t stamp_us, std::string_view iface, const CanFrame& frame);
  /// Writes buffered lines out; throws std::runtime_error naming the file when that fails. The
  /// destructor flushes too but cannot report a failure: call Flush() before closing a log
  /// whose completeness matters.
  void Flush();
  [[nodiscard]] std::uint64_t LinesWritten() const noexcept { return lines_; }

 private:
  std::filesystem::path path_;
  std::ofstream out_;
  std::uint64_t lines_ = 0;
};

/// Writes the `candump -l` log of a channel's frames from the real-time loop: each Record()
/// formats one line into a buffer allocated at open (no allocation, no system call); the buffer
/// goes to the file with one write(2) once it holds `flush_bytes` or more, and at Flush(). So a
/// bus log costs a system call per some thousand frames, not one per frame, and no process of
/// its own (candump). The lines are those of can-utils' `candump -l` for the same frames.
///
/// Lifecycle: construct = open (throws std::runtime_error naming the file); Record(), Flush()
/// (noexcept; a failed write loses the lines it held and is counted, LinesLost()); destroy =
/// Flush() + close. Single-threaded. Not copyable or movable.
class CandumpRecorder {
 public:
  /// Opens (truncates) `path`. `buffer_bytes` >= 4096.
  explicit CandumpRecorder(const std::filesystem::path& path, std::size_t buffer_bytes = 1 << 20);
  CandumpRecorder(const CandumpRecorder&) = delete;
  CandumpRecorder& operator=(const CandumpRecorder&) = delete;
  CandumpRecorder(CandumpRecorder&&) = delete;
  CandumpRecorder& operator=(CandumpRecorder&&) = delete;
  ~CandumpRecorder();

  /// One line for `frame` on `iface` at `stamp_ns` [ns since the Unix epoch] (truncated to us
  /// as candump does). Real-time safe.
  void Record(std::int64_t stamp_ns, std::string_view iface, const CanFrame& frame) noexcept;
  /// Writes out what is buffered. @returns false when a write failed (since open).
  bool Flush() noexcept;
  [[nodiscard]] std::uint64_t LinesRecorded() const noexcept { return lines_; }
  /// Lines lost to failed writes (disk full, I/O error).
  [[nodiscard]] std::uint64_t LinesLost() const noexcept { return lost_; }
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
  std::size_t lines_in_buffer_ = 0;
  std::size_t flush_bytes_ = 0;
  std::uint64_t lines_ = 0;
  std::uint64_t lost_ = 0;
  bool failed_ = false;
};

}  // namespace exo::hil
