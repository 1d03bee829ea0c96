#pragma once
/// @file
/// What the fuzz targets of tests/fuzz share (docs/fuzzing.md): the scratch file a path-only
/// loader reads, the binary frame records the frame-level targets take, and the checks of the
/// error policy (a documented exception whose message names its source; anything else aborts,
/// so libFuzzer reports it as a crash with the input that caused it).

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <span>
#include <string>
#include <string_view>
#include <typeinfo>

#include "exo/hil/can_frame.hpp"
#include "exo/support/config_error.hpp"

namespace exo::fuzz {

/// The repository root (for the configuration files a target loads once).
inline constexpr std::string_view kSourceDir = EXO_SOURCE_DIR;

/// Aborts with `what` on stderr: libFuzzer reports the input as a crash.
[[noreturn]] inline void Fail(std::string_view target, std::string_view what) {
  std::fprintf(stderr, "fuzz %.*s: %.*s\n", static_cast<int>(target.size()), target.data(),
               static_cast<int>(what.size()), what.data());
  std::abort();
}

/// A documented error: its message must name `source` (the file or label the input was given
/// as), as the error policy says (docs/architecture.md "Real-time rules").
inline void CheckNamesSource(std::string_view target, const std::exception& e,
                             std::string_view source) {
  if (std::string_view(e.what()).find(source) == std::string_view::npos) {
    Fail(target,
         std::string("error message does not name '") + std::string(source) + "': " + e.what());
  }
}

/// An exception the target does not document: abort naming its type and message.
[[noreturn]] inline void Undocumented(std::string_view target, const std::exception& e) {
  Fail(target, std::string("undocumented exception ") + typeid(e).name() + ": " + e.what());
}

/// Runs `load` (a configuration loader): true when it returned, false when it threw
/// exo::support::ConfigError naming `source`; any other exception aborts.
template <typename Load>
bool LoadsOrConfigError(std::string_view target, std::string_view source, Load&& load) {
  try {
    load();
    return true;
  } catch (const exo::support::ConfigError& e) {
    CheckNamesSource(target, e, source);
    return false;
  } catch (const std::exception& e) {
    Undocumented(target, e);
  }
}

/// A file in /tmp, one per process and target, rewritten with each input (for loaders that only
/// take a path). Removed at exit.
class ScratchFile {
 public:
  explicit ScratchFile(std::string_view name)
      : path_("/tmp/exohil-fuzz-" + std::to_string(::getpid()) + "-" + std::string(name)) {}
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;
  ~ScratchFile() { std::remove(path_.c_str()); }

  /// Replaces the file's contents with `bytes`; returns its path.
  const std::string& Write(const std::uint8_t* bytes, std::size_t size) {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes), static_cast<std::streamsize>(size));
    out.close();
    if (!out) Fail("ScratchFile", "cannot write " + path_);
    return path_;
  }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
};

/// Reads the binary frame records of the frame-level targets (tests/fuzz/make_frame_seeds.py
/// writes them from candump logs). One record:
///
///     byte 0     flags: bit 0 extended, 1 remote, 2 FD, 3 error frame, 4..5 FD flags (BRS,
///                ESI), 6..7 the target's own selector (interface, time step)
///     bytes 1..4 identifier, little-endian
///     byte 5     length
///     then       the payload: `length` bytes (after the frame is made valid, below; none for
///                a remote frame), missing bytes read as 0
///
/// Each record is made a frame that CanFrame::Valid() accepts, as every channel delivers: the
/// id masked to 11 or 29 bits (error classes for an error frame), an FD frame not remote and
/// its length rounded up to a valid FD length, a classic one at most 8 bytes without FD flags.
class FrameRecords {
 public:
  FrameRecords(const std::uint8_t* data, std::size_t size) noexcept : bytes_(data, size) {}

  /// The next frame and its selector (0..3); false when the input is used up.
  bool Next(hil::CanFrame& frame, unsigned& selector) noexcept {
    if (pos_ >= bytes_.size()) return false;
    const std::uint8_t flags = Byte();
    std::uint32_t id = 0;
    for (int i = 0; i < 4; ++i) id |= static_cast<std::uint32_t>(Byte()) << (8 * i);
    std::size_t len = Byte();
    frame = hil::CanFrame{};
    frame.extended = (flags & 0x01U) != 0;
    frame.remote = (flags & 0x02U) != 0;
    frame.fd = (flags & 0x04U) != 0;
    frame.error = (flags & 0x08U) != 0;
    selector = (flags >> 6) & 0x03U;
    if (frame.error) {
      frame.fd = false;
      frame.remote = false;
      frame.id = id & hil::kCanErrMask;
    } else {
      frame.id = id & (frame.extended ? hil::kCanEffMask : hil::kCanSffMask);
    }
    if (frame.fd) {
      frame.remote = false;
      frame.fd_flags = static_cast<std::uint8_t>((flags >> 4) & 0x03U);
      len = hil::CanFdValidLength(len > hil::kCanFdMaxDlen ? hil::kCanFdMaxDlen : len);
    } else if (len > hil::kCanMaxDlen) {
      len = hil::kCanMaxDlen;
    }
    frame.len = static_cast<std::uint8_t>(len);
    if (!frame.remote) {
      for (std::size_t i = 0; i < len; ++i) frame.data[i] = Byte();
    }
    if (!frame.Valid()) Fail("FrameRecords", "made an invalid frame");
    return true;
  }

 private:
  std::uint8_t Byte() noexcept { return pos_ < bytes_.size() ? bytes_[pos_++] : 0; }

  std::span<const std::uint8_t> bytes_;
  std::size_t pos_ = 0;
};

}  // namespace exo::fuzz
