#include "exo/hil/candump_log.hpp"

#include <fcntl.h>
#include <net/if.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <istream>
#include <limits>
#include <sstream>
#include <system_error>

#include "exo/support/config_error.hpp"
#include "exo/support/input_files.hpp"

namespace exo::hil {
namespace {

constexpr std::array<char, 16> kHex{'0', '1', '2', '3', '4', '5', '6', '7',
                                    '8', '9', 'A', 'B', 'C', 'D', 'E', 'F'};
constexpr std::uint32_t kErrFlag = 0x20000000U;  // CAN_ERR_FLAG of linux/can.h

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// Parses hex byte pairs, skipping '.' separators between pairs.
// Returns the reason on failure, empty on success.
std::string ParseData(std::string_view text, std::size_t max_len, CanFrame& out) {
  std::size_t n = 0;
  std::size_t i = 0;
  while (i < text.size()) {
    if (text[i] == '.') {
      ++i;
      continue;
    }
    if (i + 1 >= text.size() || text[i + 1] == '.') return "odd number of hex digits in data";
    const int hi = HexValue(text[i]);
    const int lo = HexValue(text[i + 1]);
    if (hi < 0 || lo < 0) return "data is not hexadecimal";
    if (n == max_len) return "more than " + std::to_string(max_len) + " data bytes";
    out.data[n++] = static_cast<std::uint8_t>(hi * 16 + lo);
    i += 2;
  }
  out.len = static_cast<std::uint8_t>(n);
  return {};
}

}  // namespace

namespace {
/// Appends to a fixed buffer; stops (and remembers it) when it is full.
class CharOut {
 public:
  explicit CharOut(std::span<char> out) noexcept : out_(out) {}
  void Put(char c) noexcept {
    if (n_ < out_.size()) {
      out_[n_] = c;
    } else {
      full_ = true;
    }
    ++n_;
  }
  void Hex(std::uint32_t v, int digits) noexcept {
    for (int i = digits - 1; i >= 0; --i) Put(kHex[(v >> (4 * i)) & 0xFU]);
  }
  void Text(std::string_view t) noexcept {
    for (const char c : t) Put(c);
  }
  void Decimal(std::uint64_t v, int min_digits) noexcept {
    std::array<char, 24> d{};
    int k = 0;
    do {
      d[static_cast<std::size_t>(k++)] = static_cast<char>('0' + v % 10);
      v /= 10;
    } while (v != 0 || k < min_digits);
    while (k > 0) Put(d[static_cast<std::size_t>(--k)]);
  }
  [[nodiscard]] std::size_t size() const noexcept { return full_ ? 0 : n_; }

 private:
  std::span<char> out_;
  std::size_t n_ = 0;
  bool full_ = false;
};

void PutFrame(CharOut& o, const CanFrame& f) noexcept {
  if (f.error) {
    o.Hex((f.id & kCanErrMask) | kErrFlag, 8);
  } else if (f.extended) {
    o.Hex(f.id & kCanEffMask, 8);
  } else {
    o.Hex(f.id & kCanSffMask, 3);
  }
  o.Put('#');
  if (f.fd) {
    o.Put('#');
    o.Put(kHex[f.fd_flags & 0xFU]);
  } else if (f.remote) {
    o.Put('R');
    if (f.len > 0) o.Put(kHex[f.len & 0xFU]);
    return;
  }
  // A len beyond the payload array (an invalid frame, see CanFrame::Valid()) must not read past it.
  const std::size_t n = std::min<std::size_t>(f.len, f.data.size());
  for (std::size_t i = 0; i < n; ++i) {
    o.Put(kHex[f.data[i] >> 4U]);
    o.Put(kHex[f.data[i] & 0xFU]);
  }
}
}  // namespace

std::size_t FormatCandumpLine(std::int64_t stamp_us, std::string_view iface, const CanFrame& frame,
                              std::span<char> out) noexcept {
  CharOut o(out);
  const std::int64_t sec = stamp_us / 1000000;
  const std::int64_t usec = stamp_us % 1000000;
  o.Put('(');
  if (sec < 0) o.Put('-');
  o.Decimal(static_cast<std::uint64_t>(sec < 0 ? -sec : sec), 1);
  o.Put('.');
  o.Decimal(static_cast<std::uint64_t>(usec < 0 ? -usec : usec), 6);
  o.Text(") ");
  o.Text(iface);
  o.Put(' ');
  PutFrame(o, frame);
  return o.size();
}

std::string FormatCanFrame(const CanFrame& f) {
  std::array<char, kCandumpFrameTextMax> buf{};
  CharOut o(buf);
  PutFrame(o, f);
  return {buf.data(), o.size()};
}

std::string FormatCandumpLine(const CandumpRecord& r) {
  std::string s(kCandumpFrameTextMax + 32 + r.iface.size(), '\0');
  s.resize(FormatCandumpLine(r.stamp_us, r.iface, r.frame, s));
  return s;
}

std::string ParseCanFrame(std::string_view text, CanFrame& out) {
  out = CanFrame{};
  const std::size_t hash = text.find('#');
  if (hash == std::string_view::npos) return "missing '#' between id and data";
  const std::string_view id_text = text.substr(0, hash);
  if (id_text.size() != 3 && id_text.size() != 8) {
    return "id must have 3 (11-bit) or 8 (29-bit) hex digits, got " +
           std::to_string(id_text.size());
  }
  std::uint32_t id = 0;
  for (const char c : id_text) {
    const int v = HexValue(c);
    if (v < 0) return "id is not hexadecimal";
    id = id * 16U + static_cast<std::uint32_t>(v);
  }
  if (id_text.size() == 3) {
    if (id > kCanSffMask) return "11-bit id above 0x7FF";
    out.id = id;
  } else if ((id & kErrFlag) != 0U) {
    out.error = true;
    out.id = id & kCanErrMask;
  } else {
    if (id > kCanEffMask) return "29-bit id above 0x1FFFFFFF";
    out.id = id;
    out.extended = true;
  }
  std::string_view rest = text.substr(hash + 1);
  if (!rest.empty() && rest.front() == '#') {
    if (out.error) return "error frame cannot be CAN FD";
    if (rest.size() < 2) return "CAN FD frame without flags nibble";
    const int flags = HexValue(rest[1]);
    if (flags < 0) return "CAN FD flags nibble is not hexadecimal";
    // Bit 2 is CANFD_FDF, which newer kernels set on every FD frame and candump prints; the '##'
    // says as much, so it is dropped. Bit 3 has no meaning.
    if ((flags & 0x08) != 0) return "CAN FD flags nibble has the undefined bit 0x8 set";
    out.fd = true;
    out.fd_flags = static_cast<std::uint8_t>(flags & (kCanFdBrs | kCanFdEsi));
    std::string reason = ParseData(rest.substr(2), kCanFdMaxDlen, out);
    if (!reason.empty()) return reason;
    if (CanFdValidLength(out.len) != out.len) {
      return "CAN FD length " + std::to_string(out.len) + " is not a valid DLC length";
    }
    return {};
  }
  if (!rest.empty() && (rest.front() == 'R' || rest.front() == 'r')) {
    if (out.error) return "error frame cannot be remote";
    out.remote = true;
    if (rest.size() > 2) return "remote frame takes at most one DLC digit";
    if (rest.size() == 2) {
      const int dlc = HexValue(rest[1]);
      if (dlc < 0 || dlc > 8) return "remote frame DLC must be 0..8";
      out.len = static_cast<std::uint8_t>(dlc);
    }
    return {};
  }
  // Newer can-utils append "_<dlc>" for a classic DLC of 9..15 (len8_dlc); len stays 8.
  if (const std::size_t us = rest.find('_'); us != std::string_view::npos) {
    if (us + 2 != rest.size() || HexValue(rest[us + 1]) < 9) return "bad '_<dlc>' suffix";
    rest = rest.substr(0, us);
  }
  std::string reason = ParseData(rest, kCanMaxDlen, out);
  if (!reason.empty()) return reason;
  return {};
}

std::string ParseCandumpLine(std::string_view line, CandumpRecord& out) {
  out = CandumpRecord{};
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.remove_suffix(1);
  if (line.empty() || line.front() != '(') return "line must start with '(' timestamp";
  const std::size_t close = line.find(')');
  if (close == std::string_view::npos) return "timestamp without ')'";
  const std::string_view stamp = line.substr(1, close - 1);
  const std::size_t dot = stamp.find('.');
  if (dot == std::string_view::npos || stamp.size() - dot - 1 != 6) {
    return "timestamp must be seconds.microseconds with 6 decimals";
  }
  // Digits only: from_chars would take a '-' (and with it a negative time, or "-0" whose sign
  // would be lost).
  for (std::size_t i = 0; i < stamp.size(); ++i) {
    if (i != dot && (stamp[i] < '0' || stamp[i] > '9')) return "timestamp is not a number";
  }
  std::int64_t sec = 0;
  std::int64_t usec = 0;
  const auto r1 = std::from_chars(stamp.data(), stamp.data() + dot, sec);
  const auto r2 = std::from_chars(stamp.data() + dot + 1, stamp.data() + stamp.size(), usec);
  if (r1.ec != std::errc{} || r1.ptr != stamp.data() + dot || r2.ec != std::errc{} ||
      r2.ptr != stamp.data() + stamp.size() || sec < 0) {
    return "timestamp is not a number";
  }
  // The time is kept in microseconds: a time beyond what an int64 of them holds is refused
  // before the arithmetic could overflow.
  if (sec > (std::numeric_limits<std::int64_t>::max() - usec) / 1000000) {
    return "timestamp above 9223372036854.775807 s (microseconds in 64 bits)";
  }
  out.stamp_us = sec * 1000000 + usec;
  std::string_view rest = line.substr(close + 1);
  if (rest.empty() || rest.front() != ' ') return "expected ' ' after timestamp";
  rest.remove_prefix(1);
  const std::size_t space = rest.find(' ');
  if (space == std::string_view::npos || space == 0) return "expected 'iface ID#DATA'";
  out.iface = std::string(rest.substr(0, space));
  std::string_view frame = rest.substr(space + 1);
  // candump -l may append " R" / " T" (direction) in some versions; -l of can-utils 2020.11
  // does not. Accept and ignore a trailing single-letter field.
  if (const std::size_t sp = frame.find(' '); sp != std::string_view::npos) {
    const std::string_view tail = frame.substr(sp + 1);
    if (tail != "R" && tail != "T") return "unexpected text after the frame";
    frame = frame.substr(0, sp);
  }
  return ParseCanFrame(frame, out.frame);
}

CandumpParseError::CandumpParseError(const std::string& source, const CandumpError& e)
    : std::runtime_error(source + ":" + std::to_string(e.line) + ": " + e.reason + ": '" + e.text +
                         "'"),
      error_(e) {}

CandumpLog ReadCandumpLog(std::istream& in, const std::string& source, CorruptLine policy) {
  CandumpLog log;
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::string_view view(line);
    while (!view.empty() && std::isspace(static_cast<unsigned char>(view.front()))) {
      view.remove_prefix(1);
    }
    if (view.empty() || view.front() == '#') continue;
    CandumpRecord rec;
    std::string reason = ParseCandumpLine(view, rec);
    if (reason.empty()) {
      log.records.push_back(std::move(rec));
      continue;
    }
    CandumpError err{number, std::move(reason), line};
    if (policy == CorruptLine::kThrow) throw CandumpParseError(source, err);
    log.errors.push_back(std::move(err));
  }
  return log;
}

CandumpLog ReadCandumpLog(const std::filesystem::path& path, CorruptLine policy) {
  // A folder or a missing file named; an empty log is a log of no frames.
  std::string text;
  try {
    text = support::ReadInputFile(path, "a candump log", support::EmptyFile::kAllow);
  } catch (const support::ConfigError& e) {
    throw std::runtime_error(std::string(e.what()) + " (a candump log)");
  }
  std::istringstream in(text);
  return ReadCandumpLog(in, path.string(), policy);
}

CandumpWriter::CandumpWriter(const std::filesystem::path& path) : path_(path), out_(path) {
  if (!out_) throw std::runtime_error(path.string() + ": cannot open candump log for writing");
}

CandumpWriter::~CandumpWriter() { out_.flush(); }

void CandumpWriter::Write(const CandumpRecord& record) {
  out_ << FormatCandumpLine(record) << '\n';
  // A full disk shows here (when the stream's buffer is written out), not only at Flush(): the
  // caller learns which line was the first one lost.
  if (!out_) {
    throw std::runtime_error(path_.string() + ": write failed after " + std::to_string(lines_) +
                             " lines");
  }
  ++lines_;
}

void CandumpWriter::Write(std::int64_t stamp_us, std::string_view iface, const CanFrame& frame) {
  Write(CandumpRecord{stamp_us, std::string(iface), frame});
}

void CandumpWriter::Flush() {
  out_.flush();
  if (!out_) throw std::runtime_error(path_.string() + ": write failed");
}

}  // namespace exo::hil

namespace exo::hil {

CandumpRecorder::CandumpRecorder(const std::filesystem::path& path, std::size_t buffer_bytes)
    : path_(path), buffer_(std::max<std::size_t>(buffer_bytes, 4096)) {
  // Room for one more line above the flush mark, so Record() never needs a second write.
  flush_bytes_ = buffer_.size() - (kCandumpFrameTextMax + 64 + IFNAMSIZ);
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw std::runtime_error(path.string() + ": cannot open the bus log for writing (" +
                             std::generic_category().message(errno) + ")");
  }
}

CandumpRecorder::~CandumpRecorder() {
  (void)Flush();
  ::close(fd_);
}

void CandumpRecorder::Record(std::int64_t stamp_ns, std::string_view iface,
                             const CanFrame& frame) noexcept {
  const std::size_t n =
      FormatCandumpLine(stamp_ns / 1000, iface, frame,
                        std::span<char>(buffer_).subspan(used_, buffer_.size() - used_ - 1));
  if (n == 0) {  // an interface name longer than IFNAMSIZ: cannot happen on SocketCAN
    ++lost_;
    return;
  }
  used_ += n;
  buffer_[used_++] = '\n';
  ++lines_in_buffer_;
  ++lines_;
  if (used_ >= flush_bytes_) (void)Flush();
}

bool CandumpRecorder::Flush() noexcept {
  std::size_t off = 0;
  while (off < used_) {
    const ssize_t w = ::write(fd_, buffer_.data() + off, used_ - off);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      // Lines not written are lost; count them (a partly written line counts as lost).
      failed_ = true;
      std::size_t kept = 0;
      for (std::size_t i = 0; i < off; ++i) kept += buffer_[i] == '\n' ? 1 : 0;
      lost_ += lines_in_buffer_ - kept;
      break;
    }
    off += static_cast<std::size_t>(w);
  }
  used_ = 0;
  lines_in_buffer_ = 0;
  return !failed_;
}

}  // namespace exo::hil
