#include "exo/controller/runtime/signal_log.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>

namespace exo::controller {

namespace {

constexpr std::array<const char*, 6> kAxes = {"fx", "fy", "fz", "tx", "ty", "tz"};

void JointColumns(std::string& h, const char* prefix) {
  for (const std::string_view j : kJointNames) {
    h += ",";
    h += prefix;
    h += j;
  }
}

void Joints(std::FILE* f, const JointVector& v) {
  for (int i = 0; i < kJoints; ++i) std::fprintf(f, ",%.6g", v(i));
}

}  // namespace

std::string SignalLog::Header() {
  std::string h = "cycle,t_s";
  JointColumns(h, "q_");
  JointColumns(h, "qd_");
  JointColumns(h, "qdd_");
  const auto column = [&h](std::string_view prefix, std::string_view cuff, std::string_view tail) {
    h += prefix;
    h += cuff;
    h += tail;
  };
  for (const std::string_view c : kCuffNames) {
    for (const char* a : kAxes) {
      column(",w_", c, "_");
      h += a;
    }
  }
  for (const std::string_view c : kCuffNames) {
    column(",kf_", c, "_y");
    column(",kf_", c, "_z");
    column(",kt_", c, "_z");
    column(",kt_", c, "_y");
  }
  h += ",kc_elbow,kc_wrist,intent_elbow,intent_wrist,pc_elbow,pc_wrist";
  JointColumns(h, "tau_com_");
  JointColumns(h, "tau_inertia_");
  JointColumns(h, "tau_coriolis_");
  JointColumns(h, "tau_gravity_");
  JointColumns(h, "tau_friction_");
  JointColumns(h, "tau_bas_");
  JointColumns(h, "tau_fcm_");
  JointColumns(h, "tau_ft_");
  JointColumns(h, "tau_cmd_");
  JointColumns(h, "tau_out_");
  JointColumns(h, "tau_human_");
  JointColumns(h, "tau_breakaway_");
  JointColumns(h, "tau_net_");
  h += ",state,cause,signals,drives_fresh,sensors_fresh";
  return h;
}

SignalLog::SignalLog(const std::filesystem::path& path, std::size_t capacity)
    : ring_(std::max<std::size_t>(capacity, 16) + 1) {
  file_ = std::fopen(path.string().c_str(), "w");
  if (file_ == nullptr) {
    throw std::runtime_error("log: " + path.string() + ": cannot be opened for writing: " +
                             std::generic_category().message(errno));
  }
  std::fprintf(file_, "# exo-controller signal log, format 2 (docs/controller.md)\n%s\n",
               Header().c_str());
  thread_ = std::thread([this] { Run(); });
}

SignalLog::~SignalLog() { Close(); }

bool SignalLog::Push(const SignalRecord& r) noexcept {
  const std::size_t head = head_.load(std::memory_order_relaxed);
  const std::size_t next = (head + 1) % ring_.size();
  if (next == tail_.load(std::memory_order_acquire)) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  ring_[head] = r;
  head_.store(next, std::memory_order_release);
  return true;
}

void SignalLog::Run() noexcept {
  for (;;) {
    const bool stopping = stop_.load(std::memory_order_acquire);
    std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    while (tail != head) {
      WriteRow(ring_[tail]);
      tail = (tail + 1) % ring_.size();
      tail_.store(tail, std::memory_order_release);
    }
    if (stopping) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (std::fflush(file_) != 0) write_error_ = true;
}

void SignalLog::WriteRow(const SignalRecord& r) noexcept {
  std::FILE* f = file_;
  std::fprintf(f, "%llu,%.6f", static_cast<unsigned long long>(r.cycle), r.t_s);
  Joints(f, r.input.q);
  Joints(f, r.input.qd);
  Joints(f, r.input.qdd);
  for (const Wrench& w : r.input.wrench) {
    for (int a = 0; a < 6; ++a) std::fprintf(f, ",%.6g", w(a));
  }
  for (int c = 0; c < kCuffs; ++c) {
    const auto cu = static_cast<std::size_t>(c);
    std::fprintf(f, ",%.6g,%.6g,%.6g,%.6g", r.terms.k_f[cu][0], r.terms.k_f[cu][1],
                 r.terms.k_t[cu][0], r.terms.k_t[cu][1]);
  }
  std::fprintf(f, ",%.6g,%.6g,%u,%u,%.6g,%.6g", r.terms.k_c_elbow, r.terms.k_c_wrist,
               unsigned{r.terms.intent_elbow}, unsigned{r.terms.intent_wrist}, r.terms.p_c_elbow,
               r.terms.p_c_wrist);
  Joints(f, r.terms.tau_com);
  Joints(f, r.terms.tau_inertia);
  Joints(f, r.terms.tau_coriolis);
  Joints(f, r.terms.tau_gravity);
  Joints(f, r.terms.tau_friction);
  Joints(f, r.terms.tau_bas);
  Joints(f, r.terms.tau_fcm);
  Joints(f, r.terms.tau_ft);
  Joints(f, r.terms.tau_cmd);
  Joints(f, r.tau_out);
  Joints(f, r.terms.tau_human);
  Joints(f, r.terms.tau_breakaway);
  Joints(f, r.terms.tau_net);
  const std::string_view state = ToString(r.state);
  const std::string_view cause = ToString(r.cause);
  const int n =
      std::fprintf(f, ",%.*s,%.*s,%u,%u,%u\n", static_cast<int>(state.size()), state.data(),
                   static_cast<int>(cause.size()), cause.data(), unsigned{r.signal_status},
                   unsigned{r.drives_fresh}, unsigned{r.sensors_fresh});
  if (n < 0) write_error_ = true;
  written_.fetch_add(1, std::memory_order_relaxed);
}

void SignalLog::Close() noexcept {
  if (file_ == nullptr) return;
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  if (std::fclose(file_) != 0) write_error_ = true;
  file_ = nullptr;
}

}  // namespace exo::controller
