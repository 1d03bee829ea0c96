#include "exo/hil/socketcan_channel.hpp"

#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/if_arp.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>

#include <algorithm>
#include <boost/system/error_code.hpp>
#include <cerrno>
#include <climits>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <system_error>
#include <utility>
#include <vector>

namespace exo::hil {

static_assert(CanFilter::kFilterEff == CAN_EFF_FLAG && CanFilter::kFilterRtr == CAN_RTR_FLAG);
static_assert(kCanFdBrs == CANFD_BRS && kCanFdEsi == CANFD_ESI);
static_assert(kCanErrMask == CAN_ERR_MASK && can_err::kBusOff == CAN_ERR_BUSOFF &&
              can_err::kRestarted == CAN_ERR_RESTARTED && can_err::kCtrl == CAN_ERR_CRTL);
static_assert(offsetof(::can_frame, data) == offsetof(::canfd_frame, data) &&
              offsetof(::can_frame, len) == offsetof(::canfd_frame, len) &&
              sizeof(::can_frame) == CAN_MTU && sizeof(::canfd_frame) == CANFD_MTU);

namespace socketcan {

std::size_t ToKernel(const CanFrame& f, ::canfd_frame& out) noexcept {
  if (f.error || !f.Valid()) return 0;
  std::memset(&out, 0, sizeof(out));
  out.can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0U);
  out.len = f.len;
  if (f.fd) {
    out.flags = static_cast<std::uint8_t>((f.fd_flags & (CANFD_BRS | CANFD_ESI)) | CANFD_FDF);
    std::memcpy(out.data, f.data.data(), f.len);
    return CANFD_MTU;
  }
  if (f.remote) {
    out.can_id |= CAN_RTR_FLAG;
  } else {
    std::memcpy(out.data, f.data.data(), f.len);
  }
  return CAN_MTU;
}

bool FromKernel(const ::canfd_frame& in, std::size_t size, CanFrame& out) noexcept {
  if (size != CAN_MTU && size != CANFD_MTU) return false;
  out = CanFrame{};
  if ((in.can_id & CAN_ERR_FLAG) != 0U) {
    out.error = true;
    out.id = in.can_id & CAN_ERR_MASK;
    out.len = CAN_ERR_DLC;
    std::memcpy(out.data.data(), in.data, CAN_ERR_DLC);
    return true;
  }
  out.extended = (in.can_id & CAN_EFF_FLAG) != 0U;
  out.id = in.can_id & (out.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  if (size == CANFD_MTU) {
    out.fd = true;
    out.fd_flags = static_cast<std::uint8_t>(in.flags & (CANFD_BRS | CANFD_ESI));
    out.len =
        static_cast<std::uint8_t>(CanFdValidLength(std::min<std::size_t>(in.len, CANFD_MAX_DLEN)));
    std::memcpy(out.data.data(), in.data, std::min<std::size_t>(in.len, CANFD_MAX_DLEN));
    return true;
  }
  out.len = std::min<std::uint8_t>(in.len, CAN_MAX_DLEN);
  if ((in.can_id & CAN_RTR_FLAG) != 0U) {
    out.remote = true;
  } else {
    std::memcpy(out.data.data(), in.data, out.len);
  }
  return true;
}

::can_filter ToKernel(const CanFilter& f) noexcept {
  ::can_filter k{};
  // Bit 29 is CAN_INV_FILTER in can_id and would select the error-frame list in can_mask: error
  // frames are governed by CAN_RAW_ERR_FILTER alone.
  k.can_id = (f.id & ~(CAN_INV_FILTER | CAN_ERR_FLAG)) | (f.invert ? CAN_INV_FILTER : 0U);
  k.can_mask = f.mask & ~CAN_ERR_FLAG;
  return k;
}

}  // namespace socketcan

namespace {

std::string ErrnoText(int err) { return std::generic_category().message(err); }

[[noreturn]] void Fail(std::string_view iface, std::string_view what, int err = 0) {
  std::string msg = "SocketCanChannel: ";
  msg += iface;
  msg += ": ";
  msg += what;
  if (err != 0) {
    msg += " (";
    msg += ErrnoText(err);
    msg += ")";
  }
  throw std::runtime_error(msg);
}

/// A socket option as Asio's SettableSocketOption / GettableSocketOption concepts want it.
template <int Level, int Name, typename T>
class Option {
 public:
  explicit Option(T v = T{}) : value_(v) {}
  template <typename P>
  int level(const P& /*unused*/) const {
    return Level;
  }
  template <typename P>
  int name(const P& /*unused*/) const {
    return Name;
  }
  template <typename P>
  const T* data(const P& /*unused*/) const {
    return &value_;
  }
  template <typename P>
  T* data(const P& /*unused*/) {
    return &value_;
  }
  template <typename P>
  std::size_t size(const P& /*unused*/) const {
    return sizeof(T);
  }
  template <typename P>
  void resize(const P& /*unused*/, std::size_t /*unused*/) {}
  [[nodiscard]] T value() const { return value_; }

 private:
  T value_;
};

/// CAN_RAW_FILTER with a variable number of filters.
class FilterOption {
 public:
  explicit FilterOption(const std::vector<::can_filter>& f) : filters_(f) {}
  template <typename P>
  int level(const P& /*unused*/) const {
    return SOL_CAN_RAW;
  }
  template <typename P>
  int name(const P& /*unused*/) const {
    return CAN_RAW_FILTER;
  }
  template <typename P>
  const void* data(const P& /*unused*/) const {
    return filters_.data();
  }
  template <typename P>
  std::size_t size(const P& /*unused*/) const {
    return filters_.size() * sizeof(::can_filter);
  }

 private:
  const std::vector<::can_filter>& filters_;
};

template <typename Opt>
void SetOption(SocketCanChannel::Socket& s, const Opt& opt, std::string_view iface,
               std::string_view what) {
  boost::system::error_code ec;
  s.set_option(opt, ec);
  if (ec) Fail(iface, std::string("cannot set ") + std::string(what), ec.value());
}

int ClampInt(std::size_t v) { return static_cast<int>(std::min<std::size_t>(v, INT_MAX / 2)); }

std::int64_t RealtimeNowNs() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

SocketCanChannel::SocketCanChannel(std::string_view interface, const SocketCanOptions& options)
    : SocketCanChannel(std::make_unique<boost::asio::io_context>(1), nullptr, interface, options) {}

SocketCanChannel::SocketCanChannel(boost::asio::io_context& io, std::string_view interface,
                                   const SocketCanOptions& options)
    : SocketCanChannel(nullptr, &io, interface, options) {}

SocketCanChannel::SocketCanChannel(std::unique_ptr<boost::asio::io_context> own,
                                   boost::asio::io_context* io, std::string_view interface,
                                   const SocketCanOptions& options)
    : own_io_(std::move(own)),
      socket_(io != nullptr ? *io : *own_io_),
      name_(interface),
      options_(options) {
  if (name_.empty() || name_.size() >= IFNAMSIZ || name_.find('/') != std::string::npos) {
    Fail(name_, "not a valid interface name");
  }
  boost::system::error_code ec;
  socket_.open(boost::asio::generic::raw_protocol(PF_CAN, CAN_RAW), ec);
  if (ec) Fail(name_, "cannot open a PF_CAN/CAN_RAW socket (kernel module can-raw?)", ec.value());
  fd_ = socket_.native_handle();

  ifreq ifr{};
  std::memcpy(ifr.ifr_name, name_.data(), name_.size());
  if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) Fail(name_, "no such interface", errno);
  ifindex_ = ifr.ifr_ifindex;
  if (::ioctl(fd_, SIOCGIFHWADDR, &ifr) < 0) Fail(name_, "cannot query the interface", errno);
  if (ifr.ifr_hwaddr.sa_family != ARPHRD_CAN) Fail(name_, "not a CAN interface");
  if (::ioctl(fd_, SIOCGIFMTU, &ifr) < 0) Fail(name_, "cannot query the MTU", errno);
  mtu_ = ifr.ifr_mtu;
  if (::ioctl(fd_, SIOCGIFFLAGS, &ifr) < 0) Fail(name_, "cannot query the flags", errno);
  if ((ifr.ifr_flags & IFF_UP) == 0) Fail(name_, "interface is down", ENETDOWN);
  if (options_.fd && mtu_ < static_cast<int>(CANFD_MTU)) {
    Fail(name_, "CAN FD requested but the interface MTU is " + std::to_string(mtu_) +
                    " (needs 72: ip link set " + name_ + " mtu 72)");
  }

  const can_err_mask_t err_mask = CAN_ERR_MASK;
  SetOption(socket_, Option<SOL_CAN_RAW, CAN_RAW_ERR_FILTER, can_err_mask_t>(err_mask), name_,
            "CAN_RAW_ERR_FILTER");
  SetOption(socket_, Option<SOL_CAN_RAW, CAN_RAW_LOOPBACK, int>(options_.loopback ? 1 : 0), name_,
            "CAN_RAW_LOOPBACK");
  SetOption(socket_, Option<SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, int>(options_.receive_own ? 1 : 0),
            name_, "CAN_RAW_RECV_OWN_MSGS");
  if (options_.fd) {
    SetOption(socket_, Option<SOL_CAN_RAW, CAN_RAW_FD_FRAMES, int>(1), name_, "CAN_RAW_FD_FRAMES");
  }
  SetOption(socket_, Option<SOL_SOCKET, SO_TIMESTAMPNS, int>(1), name_, "SO_TIMESTAMPNS");
  SetOption(socket_, Option<SOL_SOCKET, SO_RXQ_OVFL, int>(1), name_, "SO_RXQ_OVFL");
  if (options_.rcvbuf > 0) {
    socket_.set_option(Option<SOL_SOCKET, SO_RCVBUFFORCE, int>(ClampInt(options_.rcvbuf)), ec);
    if (ec) {  // not privileged: the plain option, capped at net.core.rmem_max
      SetOption(socket_, Option<SOL_SOCKET, SO_RCVBUF, int>(ClampInt(options_.rcvbuf)), name_,
                "SO_RCVBUF");
    }
  }
  if (options_.sndbuf > 0) {
    socket_.set_option(Option<SOL_SOCKET, SO_SNDBUFFORCE, int>(ClampInt(options_.sndbuf)), ec);
    if (ec) {
      SetOption(socket_, Option<SOL_SOCKET, SO_SNDBUF, int>(ClampInt(options_.sndbuf)), name_,
                "SO_SNDBUF");
    }
  }

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex_;
  socket_.bind(boost::asio::generic::raw_protocol::endpoint(&addr, sizeof(addr), CAN_RAW), ec);
  if (ec) Fail(name_, "cannot bind", ec.value());
  socket_.non_blocking(true, ec);
  if (ec) Fail(name_, "cannot make the socket non-blocking", ec.value());
}

SocketCanChannel::~SocketCanChannel() {
  boost::system::error_code ec;
  socket_.close(ec);  // before own_io_ goes (members are destroyed in reverse order anyway)
}

std::string_view SocketCanChannel::Name() const noexcept { return name_; }

void SocketCanChannel::SetFilters(std::span<const CanFilter> filters) {
  if (filters.size() > CAN_RAW_FILTER_MAX) {
    Fail(name_, "too many filters: " + std::to_string(filters.size()) + " > " +
                    std::to_string(CAN_RAW_FILTER_MAX));
  }
  std::vector<::can_filter> k;
  if (filters.empty()) {
    k.push_back(::can_filter{0, 0});  // the default: everything (zero filters = nothing)
  } else {
    k.reserve(filters.size());
    for (const CanFilter& f : filters) k.push_back(socketcan::ToKernel(f));
  }
  SetOption(socket_, FilterOption(k), name_, "CAN_RAW_FILTER");
}

void SocketCanChannel::NoteErrno(int err) noexcept {
  last_errno_.store(err, std::memory_order_relaxed);
}

namespace {
/// Control buffer of one received message: SO_TIMESTAMPNS and SO_RXQ_OVFL, with room to spare.
struct alignas(cmsghdr) RxControl {
  std::array<char, CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t)) + 64> bytes;
};
}  // namespace

SendStatus SocketCanChannel::Precheck(const CanFrame& frame, ::canfd_frame& k,
                                      std::size_t& size) noexcept {
  size = socketcan::ToKernel(frame, k);
  if (size == 0 || (frame.fd && !options_.fd)) {
    tx_invalid_.fetch_add(1, std::memory_order_relaxed);
    return SendStatus::kInvalidFrame;
  }
  if (state_.load(std::memory_order_relaxed) == BusState::kBusOff) {
    tx_dropped_busoff_.fetch_add(1, std::memory_order_relaxed);
    return SendStatus::kBusOff;
  }
  return SendStatus::kOk;
}

SendStatus SocketCanChannel::CountSendError(int err) noexcept {
  NoteErrno(err);
  if (err == ENOBUFS || err == EAGAIN || err == EWOULDBLOCK) {
    tx_dropped_full_.fetch_add(1, std::memory_order_relaxed);
    return SendStatus::kBufferFull;
  }
  tx_errors_.fetch_add(1, std::memory_order_relaxed);
  return SendStatus::kError;
}

SendStatus SocketCanChannel::Send(const CanFrame& frame) noexcept {
  ::canfd_frame k{};
  std::size_t size = 0;
  if (const SendStatus pre = Precheck(frame, k, size); pre != SendStatus::kOk) return pre;
  ssize_t n = 0;
  do {
    n = ::send(fd_, &k, size, MSG_DONTWAIT);
  } while (n < 0 && errno == EINTR);
  if (n == static_cast<ssize_t>(size)) {
    tx_frames_.fetch_add(1, std::memory_order_relaxed);
    return SendStatus::kOk;
  }
  return CountSendError(n < 0 ? errno : EIO);  // a short write of a CAN frame does not happen
}

std::size_t SocketCanChannel::SendBatch(std::span<const CanFrame> frames,
                                        std::span<SendStatus> status) noexcept {
  // Up to kBatch frames per sendmmsg(2): the kernel sends message after message and stops at
  // the first that fails, returning how many went; that one is counted as Send() would count
  // it and the rest are tried again. So the outcome is frame for frame that of Send() calls,
  // in one system call while nothing fails. The bus-off check is made for the whole group
  // before the call (Send() makes it per frame; the state can only change on Receive()).
  constexpr std::size_t kBatch = 64;
  std::array<::canfd_frame, kBatch> k{};
  std::array<iovec, kBatch> iov{};
  std::array<mmsghdr, kBatch> msg{};
  std::array<std::size_t, kBatch> index{};  // frames[] index of each message
  const bool want_status = status.size() >= frames.size();
  std::size_t ok = 0;
  std::size_t next = 0;
  while (next < frames.size()) {
    std::size_t m = 0;
    for (; next < frames.size() && m < kBatch; ++next) {
      std::size_t size = 0;
      const SendStatus pre = Precheck(frames[next], k[m], size);
      if (pre != SendStatus::kOk) {
        if (want_status) status[next] = pre;
        continue;
      }
      iov[m] = iovec{&k[m], size};
      msg[m] = mmsghdr{};
      msg[m].msg_hdr.msg_iov = &iov[m];
      msg[m].msg_hdr.msg_iovlen = 1;
      index[m] = next;
      ++m;
    }
    std::size_t done = 0;
    while (done < m) {
      const int r = ::sendmmsg(fd_, &msg[done], static_cast<unsigned>(m - done), MSG_DONTWAIT);
      if (r < 0 && errno == EINTR) continue;
      if (r > 0) {
        for (std::size_t i = done; i < done + static_cast<std::size_t>(r); ++i) {
          if (want_status) status[index[i]] = SendStatus::kOk;
        }
        tx_frames_.fetch_add(static_cast<std::uint64_t>(r), std::memory_order_relaxed);
        ok += static_cast<std::size_t>(r);
        done += static_cast<std::size_t>(r);
        continue;
      }
      // Message `done` failed (r < 0; r == 0 does not happen for m - done > 0).
      const SendStatus s = CountSendError(r < 0 ? errno : EIO);
      if (want_status) status[index[done]] = s;
      ++done;
    }
  }
  return ok;
}

bool SocketCanChannel::TakeMessage(const msghdr& msg, const ::canfd_frame& k, std::size_t n,
                                   ReceivedFrame& out) noexcept {
  bool have_stamp = false;
  for (const cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr;
       c = CMSG_NXTHDR(const_cast<msghdr*>(&msg), const_cast<cmsghdr*>(c))) {  // NOLINT
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SO_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
      out.stamp_ns = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
      have_stamp = true;
    } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
      std::uint32_t drops = 0;
      std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
      const std::uint32_t delta = drops - last_ovfl_;  // modulo 2^32, as the kernel's counter
      last_ovfl_ = drops;
      if (delta != 0U) rx_dropped_.fetch_add(delta, std::memory_order_relaxed);
    }
  }
  if ((msg.msg_flags & MSG_TRUNC) != 0 || !socketcan::FromKernel(k, n, out.frame)) {
    // Not a CAN / CAN FD frame (CAN XL is never enabled, so this does not happen): a counted
    // drop, and on to the next.
    rx_dropped_.fetch_add(1, std::memory_order_relaxed);
    NoteErrno(EPROTO);
    return false;
  }
  if (!have_stamp) out.stamp_ns = RealtimeNowNs();
  out.own = (msg.msg_flags & MSG_CONFIRM) != 0;
  if (out.frame.error) {
    rx_error_frames_.fetch_add(1, std::memory_order_relaxed);
    state_.store(NextBusState(state_.load(std::memory_order_relaxed), out.frame),
                 std::memory_order_relaxed);
  } else {
    rx_frames_.fetch_add(1, std::memory_order_relaxed);
    if (out.own) rx_own_frames_.fetch_add(1, std::memory_order_relaxed);
    // A controller in bus-off takes no part in the bus, so a frame queued after the bus-off
    // report was received after it recovered. Without this, recovery that no
    // CAN_ERR_RESTARTED frame announces (the interface set down and up again) would leave
    // Send() refusing forever. (An own frame proves nothing: it is the echo of a send.)
    if (!out.own && state_.load(std::memory_order_relaxed) == BusState::kBusOff) {
      state_.store(BusState::kErrorActive, std::memory_order_relaxed);
    }
  }
  return true;
}

bool SocketCanChannel::Receive(ReceivedFrame& out) noexcept {
  for (;;) {
    ::canfd_frame k{};
    RxControl control{};
    iovec iov{&k, sizeof(k)};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control.bytes.data();
    msg.msg_controllen = control.bytes.size();
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) NoteErrno(errno);
      return false;
    }
    if (TakeMessage(msg, k, static_cast<std::size_t>(n), out)) return true;
  }
}

std::size_t SocketCanChannel::ReceiveBatch(std::span<ReceivedFrame> out) noexcept {
  // Up to kBatch frames per recvmmsg(2) (MSG_DONTWAIT: it returns what is queued, stopping at
  // the first empty read), so one call drains the socket unless more than kBatch wait.
  constexpr std::size_t kBatch = 64;
  std::array<::canfd_frame, kBatch> k;    // NOLINT(cppcoreguidelines-pro-type-member-init)
  std::array<RxControl, kBatch> control;  // NOLINT(cppcoreguidelines-pro-type-member-init)
  std::array<iovec, kBatch> iov{};
  std::array<mmsghdr, kBatch> msg{};
  std::size_t taken = 0;
  while (taken < out.size()) {
    const std::size_t want = std::min(kBatch, out.size() - taken);
    for (std::size_t i = 0; i < want; ++i) {
      iov[i] = iovec{&k[i], sizeof(::canfd_frame)};
      msg[i] = mmsghdr{};
      msg[i].msg_hdr.msg_iov = &iov[i];
      msg[i].msg_hdr.msg_iovlen = 1;
      msg[i].msg_hdr.msg_control = control[i].bytes.data();
      msg[i].msg_hdr.msg_controllen = control[i].bytes.size();
    }
    const int r = ::recvmmsg(fd_, msg.data(), static_cast<unsigned>(want), MSG_DONTWAIT, nullptr);
    if (r < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) NoteErrno(errno);
      return taken;
    }
    for (int i = 0; i < r; ++i) {
      if (TakeMessage(msg[static_cast<std::size_t>(i)].msg_hdr, k[static_cast<std::size_t>(i)],
                      msg[static_cast<std::size_t>(i)].msg_len, out[taken])) {
        ++taken;
      }
    }
    if (static_cast<std::size_t>(r) < want) return taken;  // drained
  }
  return taken;
}

void SocketCanChannel::TakeSocketError() noexcept {
  int err = 0;
  socklen_t len = sizeof(err);
  if (::getsockopt(fd_, SOL_SOCKET, SO_ERROR, &err, &len) == 0 && err != 0) NoteErrno(err);
}

namespace {
/// A wait's timeout as ppoll(2) takes it, clamped to [0, one year].
timespec TimeoutSpec(std::chrono::nanoseconds timeout) noexcept {
  const auto max_wait = std::chrono::hours(24 * 365);
  const auto ns =
      std::clamp<std::chrono::nanoseconds>(timeout, std::chrono::nanoseconds::zero(), max_wait)
          .count();
  return timespec{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
}

/// ppoll(2), restarted on EINTR. Linux writes the time not slept back into `left`, so a wait
/// that goes on (after EINTR or a socket error) goes on with what is left without reading the
/// clock: a wait costs one system call (a clock read is one more under User-Mode Linux).
int PollFor(pollfd* fds, nfds_t n, timespec& left) noexcept {
  for (;;) {
    const int r = ::ppoll(fds, n, &left, nullptr);
    if (r >= 0 || errno != EINTR) return r;
  }
}

bool TimeLeft(const timespec& left) noexcept { return left.tv_sec > 0 || left.tv_nsec > 0; }
}  // namespace

bool SocketCanChannel::Wait(std::chrono::nanoseconds timeout) noexcept {
  timespec left = TimeoutSpec(timeout);
  for (;;) {
    pollfd p{fd_, POLLIN, 0};
    const int r = PollFor(&p, 1, left);
    if (r < 0) {
      NoteErrno(errno);
      return false;
    }
    if (r == 0) return false;
    if ((p.revents & POLLIN) != 0) return true;
    if ((p.revents & POLLERR) != 0) {
      TakeSocketError();
      if (TimeLeft(left)) continue;
    }
    return false;
  }
}

BusState SocketCanChannel::State() const noexcept { return state_.load(std::memory_order_relaxed); }

ChannelStats SocketCanChannel::Stats() const noexcept {
  ChannelStats s;
  s.tx_frames = tx_frames_.load(std::memory_order_relaxed);
  s.rx_frames = rx_frames_.load(std::memory_order_relaxed);
  s.rx_own_frames = rx_own_frames_.load(std::memory_order_relaxed);
  s.rx_error_frames = rx_error_frames_.load(std::memory_order_relaxed);
  s.tx_dropped_full = tx_dropped_full_.load(std::memory_order_relaxed);
  s.tx_dropped_busoff = tx_dropped_busoff_.load(std::memory_order_relaxed);
  s.tx_invalid = tx_invalid_.load(std::memory_order_relaxed);
  s.tx_errors = tx_errors_.load(std::memory_order_relaxed);
  s.rx_dropped = rx_dropped_.load(std::memory_order_relaxed);
  s.rx_filtered = 0;
  s.last_errno = last_errno_.load(std::memory_order_relaxed);
  return s;
}

std::size_t SocketCanChannel::ReceiveBufferBytes() const {
  int v = 0;
  socklen_t len = sizeof(v);
  if (::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &v, &len) < 0) {
    Fail(name_, "cannot read SO_RCVBUF", errno);
  }
  return static_cast<std::size_t>(v);
}

std::size_t SocketCanPoller::Add(SocketCanChannel& channel) {
  if (std::find(channels_.begin(), channels_.begin() + static_cast<std::ptrdiff_t>(count_),
                &channel) != channels_.begin() + static_cast<std::ptrdiff_t>(count_)) {
    throw std::invalid_argument("SocketCanPoller: " + std::string(channel.Name()) + " added twice");
  }
  if (count_ == kMaxChannels) {
    throw std::length_error("SocketCanPoller: more than 64 channels");
  }
  channels_[count_] = &channel;
  return count_++;
}

std::size_t SocketCanPoller::Wait(std::chrono::nanoseconds timeout) noexcept {
  timespec left = TimeoutSpec(timeout);
  std::array<pollfd, kMaxChannels> fds{};
  for (;;) {
    for (std::size_t i = 0; i < count_; ++i) fds[i] = pollfd{channels_[i]->fd_, POLLIN, 0};
    const int r = PollFor(fds.data(), static_cast<nfds_t>(count_), left);
    ready_ = 0;
    if (r <= 0) return 0;
    std::size_t n = 0;
    bool had_error = false;
    for (std::size_t i = 0; i < count_; ++i) {
      if ((fds[i].revents & POLLIN) != 0) {
        ready_ |= std::uint64_t{1} << i;
        ++n;
      } else if ((fds[i].revents & POLLERR) != 0) {
        channels_[i]->TakeSocketError();
        had_error = true;
      }
    }
    if (n > 0 || !had_error || !TimeLeft(left)) return n;
  }
}

}  // namespace exo::hil
