// Faults on demand and the drive's reactions, proved from the frames on the bus: exo::sim's
// SimBus on a VirtualBus, driven frame by frame by a hand-written master (NMT, SDO, RPDO1,
// SYNC: the bytes of docs/protocol.md, not the project's Master), and every frame the
// simulator sends captured with the SYNC count it followed. The references are the protocol's
// bytes and the CiA 402 statusword masks, computed here, not taken from the code under test.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "exo/hil/candump_log.hpp"
#include "exo/hil/rft/robotous_rft.hpp"
#include "exo/hil/virtual_bus.hpp"
#include "exo/sim/devices/fault_injection.hpp"
#include "exo/sim/devices/sim_session.hpp"

namespace exo::sim::devices {
namespace {

using hil::CanFrame;
using ::testing::HasSubstr;

constexpr double kT = 0.0125;  // config/sim.yaml cycle_period_us

// CiA 402 statusword states (canopen-facts.md: mask -> value).
bool IsSwitchOnDisabled(int sw) { return (sw & 0x4F) == 0x40; }
bool IsReadyToSwitchOn(int sw) { return (sw & 0x6F) == 0x21; }
bool IsSwitchedOn(int sw) { return (sw & 0x6F) == 0x23; }
bool IsOperationEnabled(int sw) { return (sw & 0x6F) == 0x27; }
bool IsQuickStopActive(int sw) { return (sw & 0x6F) == 0x07; }
bool IsFaultReactionActive(int sw) { return (sw & 0x4F) == 0x0F; }
bool IsFault(int sw) { return (sw & 0x4F) == 0x08; }

SimConfig FaultConfig() {
  SimConfig c = LoadSimConfig(std::string(EXO_SOURCE_DIR) + "/config/sim.yaml");
  c.human = false;  // the exoskeleton alone: the devices are what is tested here
  return c;
}

struct Logged {
  std::uint64_t sync = 0;  // SYNCs seen before this frame
  std::int64_t time_ns = 0;
  CanFrame frame;
};

/// The simulator on a VirtualBus, a host channel (the master) and a sniffer.
class Rig {
 public:
  explicit Rig(const std::vector<std::string>& faults, const SimConfig& config = FaultConfig()) {
    host_ = vbus_.Open();
    sniff_ = vbus_.Open();
    SessionOptions so;
    so.scenario = "elbow_flexion@1.5";
    for (const std::string& f : faults) so.faults.push_back(ParseFaultSpec(f));
    so.error_frames = [this](std::size_t, const CanFrame& f) {
      vbus_.InjectError(f);
      return true;
    };
    session_ = std::make_unique<SimSession>(config, so,
                                            [this](const hil::BusEntry&) { return vbus_.Open(); });
    session_->bus().Start(now_);
    Pump();
  }

  SimBus& bus() { return session_->bus(); }
  hil::CanChannel& host() { return *host_; }
  std::int64_t now() const { return now_; }
  std::uint64_t syncs() const { return syncs_; }
  const std::vector<Logged>& log() const { return log_; }

  /// Lets `dt_ns` of time pass (the simulator services its channel and timers).
  void Pump(std::int64_t dt_ns = 100'000) {
    now_ += dt_ns;
    session_->bus().Service(now_);
    hil::ReceivedFrame rf;
    while (sniff_->Receive(rf)) {
      if (!rf.frame.error && rf.frame.id == 0x80) ++syncs_;
      log_.push_back({syncs_, now_, rf.frame});
    }
    while (host_->Receive(rf)) {
    }
  }
  /// Lets `ns` pass in 1 ms steps (heartbeat timers run).
  void Wait(std::int64_t ns) {
    for (std::int64_t t = 0; t < ns; t += 1'000'000) Pump(1'000'000);
  }
  hil::SendStatus Send(const CanFrame& f) {
    const hil::SendStatus s = host_->Send(f);
    Pump();
    return s;
  }
  void Sync() { Send(CanFrame::Classic(0x80, {})); }
  void Rpdo(int node, int controlword, int torque) {
    const auto u = static_cast<std::uint16_t>(torque);
    Send(CanFrame::Classic(
        0x200 + static_cast<std::uint32_t>(node),
        {static_cast<std::uint8_t>(controlword & 0xFF), static_cast<std::uint8_t>(controlword >> 8),
         static_cast<std::uint8_t>(u & 0xFF), static_cast<std::uint8_t>(u >> 8)}));
  }
  /// Expedited SDO download of `size` bytes; expects the 0x60 confirmation.
  void Sdo(int node, int index, int sub, std::uint32_t value, int size) {
    const auto cs = static_cast<std::uint8_t>(size == 1 ? 0x2F : size == 2 ? 0x2B : 0x23);
    const auto n = static_cast<std::uint32_t>(node);
    const std::size_t before = log_.size();
    Send(CanFrame::Classic(
        0x600 + n,
        {cs, static_cast<std::uint8_t>(index & 0xFF), static_cast<std::uint8_t>(index >> 8),
         static_cast<std::uint8_t>(sub), static_cast<std::uint8_t>(value & 0xFF),
         static_cast<std::uint8_t>((value >> 8) & 0xFF),
         static_cast<std::uint8_t>((value >> 16) & 0xFF), static_cast<std::uint8_t>(value >> 24)}));
    bool confirmed = false;
    for (std::size_t i = before; i < log_.size(); ++i) {
      confirmed = confirmed || (log_[i].frame.id == 0x580 + n && log_[i].frame.data[0] == 0x60);
    }
    EXPECT_TRUE(confirmed) << "SDO write 0x" << std::hex << index << ":" << sub << " node "
                           << std::dec << node;
  }
  /// NMT start of every node, CST mode (0x6060 = 10) by SDO.
  void StartAll() {
    for (int n = 1; n <= 9; ++n) Sdo(n, 0x6060, 0, 10, 1);
    Send(CanFrame::Classic(0x000, {0x01, 0x00}));
  }
  /// Shutdown, switch on, enable operation: one SYNC each (SYNC k+1..k+3).
  void EnableAll() {
    for (const int cw : {0x06, 0x07, 0x0F}) {
      for (int n = 1; n <= 9; ++n) Rpdo(n, cw, 0);
      Sync();
    }
  }

  /// Frames with id `id` that followed SYNC k (before SYNC k + 1).
  std::vector<CanFrame> After(std::uint64_t k, std::uint32_t id) const {
    std::vector<CanFrame> out;
    for (const Logged& l : log_) {
      if (l.sync == k && !l.frame.error && l.frame.id == id) out.push_back(l.frame);
    }
    return out;
  }
  /// Statusword of node n in the TPDO1 after SYNC k; -1 when there is none.
  int Statusword(std::uint64_t k, int n) const {
    const auto f = After(k, 0x180 + static_cast<std::uint32_t>(n));
    if (f.size() != 1) return -1;
    return f[0].data[0] | (f[0].data[1] << 8);
  }
  /// Position in the log of the first frame `id` after SYNC k; -1 when none.
  long IndexAfter(std::uint64_t k, std::uint32_t id) const {
    for (std::size_t i = 0; i < log_.size(); ++i) {
      if (log_[i].sync == k && !log_[i].frame.error && log_[i].frame.id == id) {
        return static_cast<long>(i);
      }
    }
    return -1;
  }

 private:
  hil::VirtualBus vbus_{"vcan0"};
  std::unique_ptr<hil::VirtualBus::Channel> host_;
  std::unique_ptr<hil::VirtualBus::Channel> sniff_;
  std::unique_ptr<SimSession> session_;
  std::int64_t now_ = 0;
  std::uint64_t syncs_ = 0;
  std::vector<Logged> log_;
};

std::string Hex(const CanFrame& f) { return hil::FormatCanFrame(f); }

// ---- syntax ---------------------------------------------------------------------------------

TEST(FaultSpecTest, ParsesKindCodeTargetStartAndDuration) {
  const FaultSpec a = ParseFaultSpec("emcy=0x2310:EL2@2.5+0.5");
  EXPECT_EQ(a.kind, FaultKind::kDriveEmcy);
  EXPECT_EQ(a.code, 0x2310);
  EXPECT_EQ(a.target, "EL2");
  EXPECT_DOUBLE_EQ(a.start_s, 2.5);
  EXPECT_DOUBLE_EQ(a.duration_s, 0.5);
  const FaultSpec b = ParseFaultSpec("sensor_stuck:UA@3");
  EXPECT_EQ(b.kind, FaultKind::kSensorStuck);
  EXPECT_LT(b.duration_s, 0.0);
  EXPECT_EQ(ParseFaultSpec("emcy:6@0").code, 0x1000);  // default: generic error
  EXPECT_EQ(ParseFaultSpec("bus_off:vcan0@1+0.1").kind, FaultKind::kBusOff);
  const auto error = [](const std::string& s) {
    try {
      ParseFaultSpec(s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error("emcy:EL2"), HasSubstr("fault 'emcy:EL2': expected KIND:TARGET@START"));
  EXPECT_THAT(error("melt:EL2@1"), HasSubstr("unknown kind 'melt' (expected one of: emcy, "));
  EXPECT_THAT(error("no_tpdo=5:EL2@1"),
              HasSubstr("only emcy, tpdo_delay, tpdo_length, hard_stop, jerk, sensor_drift and "
                        "sensor_swap take =CODE"));
  EXPECT_THAT(error("emcy=0x10000:EL2@1"), HasSubstr("CODE: expected an EMCY error code"));
  EXPECT_THAT(error("emcy=:EL2@1"), HasSubstr("CODE: expected"));
  EXPECT_THAT(error("emcy:EL2@-1"), HasSubstr("START: expected seconds"));
  EXPECT_THAT(error("emcy:EL2@1+0"), HasSubstr("DURATION: expected seconds > 0"));
  EXPECT_THAT(error("emcy:@1"), HasSubstr("empty TARGET"));
  EXPECT_THAT(error("emcy:EL2@1s"), HasSubstr("(syntax KIND[=CODE]:TARGET@START[+DURATION])"));
}

TEST(FaultSpecTest, WindowCountsSyncsOfTheCyclePeriod) {
  // SYNC k samples simulated time (k - 1) T: a fault at 0.1 s begins at SYNC 9 (0.1 / 0.0125
  // + 1) and lasting 0.05 s (4 cycles) ends at SYNC 13.
  const FaultWindow w = WindowOf(ParseFaultSpec("no_tpdo:EL2@0.1+0.05"), kT);
  EXPECT_EQ(w.first_sync, 9U);
  EXPECT_EQ(w.end_sync, 13U);
  EXPECT_EQ(WindowOf(ParseFaultSpec("no_tpdo:EL2@0"), kT).first_sync, 1U);
  EXPECT_EQ(WindowOf(ParseFaultSpec("no_tpdo:EL2@0"), kT).end_sync, UINT64_MAX);
  // A duration shorter than a cycle still lasts one cycle.
  EXPECT_EQ(WindowOf(ParseFaultSpec("no_tpdo:EL2@0+0.001"), kT).end_sync, 2U);
}

TEST(FaultSpecTest, ConfigurationListAndUnknownTargetsAreErrors) {
  const SimConfig c = ParseSimConfig("faults:\n  - emcy=0x2310:EL2@1\n  - sensor_silent:UA@2+1\n",
                                     "test.yaml", ".");
  ASSERT_EQ(c.faults.size(), 2U);
  EXPECT_EQ(c.faults[1].kind, FaultKind::kSensorSilent);
  try {
    ParseSimConfig("faults:\n  - emcy=0x2310:EL2\n", "test.yaml", ".");
    ADD_FAILURE() << "no error";
  } catch (const SimConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("test.yaml:2: faults[0]: fault 'emcy=0x2310:EL2'"));
  }
  EXPECT_THROW(ParseSimConfig("faults: emcy:EL2@1\n", "test.yaml", "."), SimConfigError);
  for (const char* bad : {"emcy:EL9@1", "no_tpdo:12@1", "sensor_stuck:XX@1", "bus_off:can7@1"}) {
    try {
      Rig rig({bad});
      ADD_FAILURE() << bad << ": no error";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(std::string("fault '") + bad + "': target"));
    }
  }
}

// ---- drive faults ---------------------------------------------------------------------------

TEST(SimFaultTest, EmcyFaultSendsTheCodeThenFaultAndRefusesResetWhileItLasts) {
  Rig rig({"emcy=0x2310:EL2@0.1+0.1"});  // SYNC 9 .. 16, ends at SYNC 17
  rig.StartAll();
  rig.EnableAll();  // SYNC 1..3
  EXPECT_TRUE(IsReadyToSwitchOn(rig.Statusword(1, 6))) << std::hex << rig.Statusword(1, 6);
  EXPECT_TRUE(IsSwitchedOn(rig.Statusword(2, 6))) << std::hex << rig.Statusword(2, 6);
  EXPECT_TRUE(IsOperationEnabled(rig.Statusword(3, 6))) << std::hex << rig.Statusword(3, 6);
  for (int k = 4; k <= 10; ++k) {
    for (int n = 1; n <= 9; ++n) rig.Rpdo(n, 0x0F, 0);
    rig.Sync();
  }
  EXPECT_TRUE(rig.After(8, 0x86).empty()) << "no EMCY before the fault";
  EXPECT_TRUE(IsOperationEnabled(rig.Statusword(8, 6)));
  // SYNC 9: EMCY 0x2310, register 0x03 (generic + current), before node 6's TPDO1, which shows
  // Fault: the reaction (power stage off) completes at that SYNC, before the TPDOs are sampled.
  const auto emcy = rig.After(9, 0x86);
  ASSERT_EQ(emcy.size(), 1U);
  EXPECT_EQ(Hex(emcy[0]), "086#1023030000000000");
  EXPECT_LT(rig.IndexAfter(9, 0x86), rig.IndexAfter(9, 0x186));
  EXPECT_TRUE(IsFault(rig.Statusword(9, 6))) << std::hex << rig.Statusword(9, 6);
  EXPECT_FALSE(IsFaultReactionActive(rig.Statusword(9, 6)));
  EXPECT_TRUE(IsFault(rig.Statusword(10, 6))) << std::hex << rig.Statusword(10, 6);
  EXPECT_EQ(rig.bus().drive(5).od().Get<std::uint8_t>(0x1001, 0).value_or(0), 0x03);
  for (int n = 1; n <= 9; ++n) {
    if (n != 6) {
      EXPECT_TRUE(IsOperationEnabled(rig.Statusword(10, n))) << "node " << n;
    }
  }
  // SYNC 11: fault reset while the fault lasts: refused.
  rig.Rpdo(6, 0x80, 0);
  rig.Sync();
  EXPECT_TRUE(IsFault(rig.Statusword(11, 6)));
  for (int k = 12; k <= 16; ++k) {
    rig.Rpdo(6, 0x00, 0);
    rig.Sync();
  }
  EXPECT_TRUE(IsFault(rig.Statusword(16, 6)));
  // SYNC 17: the fault is over; a fault reset edge -> Switch on disabled and the error-reset EMCY.
  rig.Rpdo(6, 0x80, 0);
  rig.Sync();
  EXPECT_TRUE(IsSwitchOnDisabled(rig.Statusword(17, 6))) << std::hex << rig.Statusword(17, 6);
  const auto reset = rig.After(17, 0x86);
  ASSERT_EQ(reset.size(), 1U);
  EXPECT_EQ(Hex(reset[0]), "086#0000000000000000");
  EXPECT_EQ(rig.bus().stats().faults_begun, 1U);
  EXPECT_EQ(rig.bus().stats().faults_ended, 1U);
}

TEST(SimFaultTest, SilentDriveSendsNothingWhileTheOthersAnswer) {
  Rig rig({"drive_silent:EL2@0.1+0.05"});  // SYNC 9 .. 12
  rig.StartAll();
  rig.EnableAll();
  for (int k = 4; k <= 14; ++k) {
    if (k == 10) {
      // SDO upload of 0x6041 during the fault: node 6 stays silent, node 5 answers.
      rig.Send(CanFrame::Classic(0x606, {0x40, 0x41, 0x60, 0, 0, 0, 0, 0}));
      rig.Send(CanFrame::Classic(0x605, {0x40, 0x41, 0x60, 0, 0, 0, 0, 0}));
    }
    rig.Sync();
  }
  for (std::uint64_t k = 4; k <= 14; ++k) {
    const bool silent = k >= 9 && k <= 12;
    EXPECT_EQ(rig.After(k, 0x186).size(), silent ? 0U : 1U) << "TPDO1 node 6, SYNC " << k;
    EXPECT_EQ(rig.After(k, 0x286).size(), silent ? 0U : 1U) << "TPDO2 node 6, SYNC " << k;
    EXPECT_EQ(rig.After(k, 0x185).size(), 1U) << "TPDO1 node 5, SYNC " << k;
  }
  EXPECT_TRUE(rig.After(9, 0x586).empty());
  EXPECT_EQ(rig.After(9, 0x585).size(), 1U);
  // It kept listening: the TPDO after the fault shows it still in Operation enabled.
  EXPECT_TRUE(IsOperationEnabled(rig.Statusword(13, 6)));
  EXPECT_GE(rig.bus().stats().frames_muted, 9U);  // 4 x 2 TPDOs + the SDO response
}

TEST(SimFaultTest, NoTpdoAndNoHeartbeatDropOnlyThoseFrames) {
  Rig rig({"no_tpdo:EL2@0.1+0.05", "no_heartbeat:SH1@0.1+0.05"});  // SYNC 9 .. 12
  rig.StartAll();
  for (int n = 1; n <= 9; ++n) rig.Sdo(n, 0x1017, 0, 20, 2);  // heartbeat every 20 ms
  rig.EnableAll();
  for (int k = 4; k <= 14; ++k) {
    rig.Sync();
    rig.Wait(60'000'000);  // three heartbeat periods after every SYNC
  }
  for (std::uint64_t k = 5; k <= 14; ++k) {
    const bool on = k >= 9 && k <= 12;
    EXPECT_EQ(rig.After(k, 0x186).size(), on ? 0U : 1U) << "TPDO1 node 6, SYNC " << k;
    EXPECT_GE(rig.After(k, 0x706).size(), 2U) << "heartbeat node 6, SYNC " << k;
    EXPECT_EQ(rig.After(k, 0x183).size(), 1U) << "TPDO1 node 3, SYNC " << k;
    if (on) {
      EXPECT_TRUE(rig.After(k, 0x703).empty()) << "heartbeat node 3, SYNC " << k;
    } else {
      EXPECT_GE(rig.After(k, 0x703).size(), 2U) << "heartbeat node 3, SYNC " << k;
    }
  }
  EXPECT_EQ(Hex(rig.After(13, 0x703).at(0)), "703#05");  // operational again on the wire
}

// ---- sensor faults --------------------------------------------------------------------------

struct Decoded {
  hil::rft::FtReading reading;
  bool ok = false;
};

Decoded DecodeAfter(const Rig& rig, std::uint64_t k, const hil::SensorEntry& s) {
  const hil::rft::RobotousRft host(s.rft);
  hil::rft::FtDecodeState st;
  Decoded d;
  const auto a = rig.After(k, s.rft.ids.response1);
  const auto b = rig.After(k, s.rft.ids.response2);
  if (a.size() != 1 || b.size() != 1) return d;
  host.Decode(a[0], st, d.reading);
  d.ok = host.Decode(b[0], st, d.reading) == hil::rft::DecodeStatus::kReading;
  return d;
}

TEST(SimFaultTest, SensorSilentStuckSaturatedAndGarbageOnTheWire) {
  Rig rig({"sensor_silent:UA@0.1+0.05", "sensor_stuck:FA@0.1+0.05", "sensor_saturated:HA@0.1+0.05",
           "sensor_garbage:UA@0.2+0.05"});  // SYNC 9 .. 12; garbage 17 .. 20
  const hil::BusMap& map = hil::DefaultBusMap();
  const hil::SensorEntry& ua = map.sensors[0];
  const hil::SensorEntry& fa = map.sensors[1];
  const hil::SensorEntry& ha = map.sensors[2];
  for (const hil::SensorEntry& s : map.sensors) {
    rig.Send(hil::rft::RobotousRft(s.rft).StartCommand());
  }
  for (int k = 1; k <= 22; ++k) rig.Sync();
  for (std::uint64_t k = 1; k <= 22; ++k) {
    const bool on = k >= 9 && k <= 12;
    EXPECT_EQ(rig.After(k, ua.rft.ids.response1).size(), on ? 0U : 1U) << "UA SYNC " << k;
    EXPECT_EQ(rig.After(k, ua.rft.ids.response2).size(), on ? 0U : 1U) << "UA SYNC " << k;
  }
  // FA stuck: SYNC 9..12 repeat SYNC 8 byte for byte; healthy readings differ (the noise,
  // 0.05 N = 2.5 counts std), so the comparison can fail.
  const auto fa8 =
      Hex(rig.After(8, fa.rft.ids.response1).at(0)) + Hex(rig.After(8, fa.rft.ids.response2).at(0));
  const auto fa_at = [&](std::uint64_t k) {
    return Hex(rig.After(k, fa.rft.ids.response1).at(0)) +
           Hex(rig.After(k, fa.rft.ids.response2).at(0));
  };
  EXPECT_NE(fa_at(7), fa8);
  for (std::uint64_t k = 9; k <= 12; ++k) EXPECT_EQ(fa_at(k), fa8) << "SYNC " << k;
  EXPECT_NE(fa_at(13), fa8);
  // HA saturated: every axis at its range with all six overload flags (status byte 13).
  for (std::uint64_t k = 8; k <= 13; ++k) {
    const Decoded d = DecodeAfter(rig, k, ha);
    ASSERT_TRUE(d.ok) << "SYNC " << k;
    const bool on = k >= 9 && k <= 12;
    EXPECT_EQ(d.reading.overload_mask, on ? 0x3F : 0x00) << "SYNC " << k;
    EXPECT_EQ(rig.After(k, ha.rft.ids.response2).at(0).data[5], on ? 0x3F : 0x00);
    if (on) {
      for (std::size_t a = 0; a < 6; ++a) {
        const double range = a < 3 ? ha.rft.force_range_n : ha.rft.torque_range_nm;
        EXPECT_DOUBLE_EQ(std::abs(d.reading.wrench[a]), range) << "axis " << a;
      }
    }
  }
  // UA garbage: every axis beyond its range, no overload flag, new values each SYNC.
  for (std::uint64_t k = 16; k <= 21; ++k) {
    const Decoded d = DecodeAfter(rig, k, ua);
    ASSERT_TRUE(d.ok) << "SYNC " << k;
    const bool on = k >= 17 && k <= 20;
    EXPECT_EQ(d.reading.overload_mask, 0) << "SYNC " << k;
    for (std::size_t a = 0; a < 6; ++a) {
      const double range = a < 3 ? ua.rft.force_range_n : ua.rft.torque_range_nm;
      if (on) {
        EXPECT_GT(std::abs(d.reading.wrench[a]), range) << "SYNC " << k << " axis " << a;
      } else {
        EXPECT_LT(std::abs(d.reading.wrench[a]), 1.0) << "no arm: zero + noise";
      }
    }
    EXPECT_EQ(rig.After(k, ua.rft.ids.response1).at(0).data[0], 0x0B);
  }
  EXPECT_NE(Hex(rig.After(17, ua.rft.ids.response1).at(0)),
            Hex(rig.After(18, ua.rft.ids.response1).at(0)));
}

// ---- bus faults -----------------------------------------------------------------------------

TEST(SimFaultTest, BusErrorFramesSetTheHostChannelsStateAndBusOffMutesTheDevices) {
  Rig rig({"bus_passive:vcan0@0.1+0.05", "bus_warning:vcan0@0.2+0.025", "bus_off:vcan0@0.3+0.05"});
  rig.StartAll();
  const auto error_frames_after = [&](std::uint64_t k) {
    std::vector<CanFrame> out;
    for (const Logged& l : rig.log()) {
      if (l.sync == k && l.frame.error) out.push_back(l.frame);
    }
    return out;
  };
  std::vector<hil::BusState> state(40, hil::BusState::kErrorActive);
  for (std::uint64_t k = 1; k <= 24; ++k) {
    rig.Sync();
    state[k] = rig.host().State();
  }
  EXPECT_EQ(state[8], hil::BusState::kErrorActive);
  for (std::uint64_t k = 9; k <= 12; ++k) EXPECT_EQ(state[k], hil::BusState::kErrorPassive) << k;
  EXPECT_EQ(state[13], hil::BusState::kErrorActive);
  EXPECT_EQ(state[17], hil::BusState::kErrorWarning);
  EXPECT_EQ(state[19], hil::BusState::kErrorActive);
  // The error frames themselves (classes in the id, controller status in data[1]).
  ASSERT_EQ(error_frames_after(9).size(), 1U);
  EXPECT_EQ(error_frames_after(9)[0].id, hil::can_err::kCtrl);
  EXPECT_EQ(error_frames_after(9)[0].data[1], 0x30);   // rx + tx passive
  EXPECT_EQ(error_frames_after(13)[0].data[1], 0x40);  // back to error active
  EXPECT_EQ(error_frames_after(17)[0].data[1], 0x0C);  // rx + tx warning
  // Bus-off at SYNC 25: no device frame after it; the host cannot send while bus-off.
  rig.Sync();
  EXPECT_EQ(rig.host().State(), hil::BusState::kBusOff);
  EXPECT_EQ(error_frames_after(25).at(0).id, hil::can_err::kBusOff);
  EXPECT_TRUE(rig.After(25, 0x181).empty());
  EXPECT_EQ(rig.Send(CanFrame::Classic(0x80, {})), hil::SendStatus::kBusOff);
  // Recovery is timed on the simulator's clock (no SYNC can come): 0.05 s after the onset.
  rig.Wait(40'000'000);
  EXPECT_EQ(rig.host().State(), hil::BusState::kBusOff);
  rig.Wait(20'000'000);
  EXPECT_EQ(rig.host().State(), hil::BusState::kErrorActive);
  EXPECT_EQ(error_frames_after(25).back().id, hil::can_err::kRestarted);
  rig.Sync();
  EXPECT_EQ(rig.After(26, 0x181).size(), 1U) << "the devices answer again";
  EXPECT_EQ(rig.bus().stats().faults_ended, 3U);
}

// ---- over-current (I²t) ---------------------------------------------------------------------

TEST(I2tMonitorTest, TripsAfterPeakTimeAtMaxTorqueAndNeverAtContinuous) {
  // c = 1, t_peak = 0.5 s, 0x6072 = 2000: X = (4 - 1) x 0.5 = 1.5.
  I2tMonitor m({1.0, 0.5});
  int cycles = 0;
  while (!m.Update(2000, 2000, kT) && cycles < 1000) ++cycles;
  EXPECT_EQ(cycles + 1, 40);  // 0.5 s / 12.5 ms: exactly t_peak at r = m
  // At r = 1.5: (4 - 1) x 0.5 / (2.25 - 1) = 1.2 s = 96 cycles.
  I2tMonitor m2({1.0, 0.5});
  cycles = 0;
  while (!m2.Update(1500, 2000, kT) && cycles < 1000) ++cycles;
  EXPECT_EQ(cycles + 1, 96);
  // At the continuous current it never trips, nor when 0x6072 equals it.
  I2tMonitor m3({1.0, 0.5});
  I2tMonitor m4({1.0, 0.5});
  bool tripped = false;
  for (int i = 0; i < 100'000; ++i) {
    tripped = tripped || m3.Update(1000, 2000, kT) || m4.Update(1000, 1000, kT);
  }
  EXPECT_FALSE(tripped);
  // Cooling: after a trip, zero torque lowers the load by c² per second.
  I2tMonitor m5({1.0, 0.5});
  for (int i = 0; i < 40; ++i) m5.Update(2000, 2000, kT);
  EXPECT_DOUBLE_EQ(m5.load(), 1.0);
  for (int i = 0; i < 40; ++i) m5.Update(0, 2000, kT);  // 0.5 s x 1 = 0.5 of X = 1.5
  EXPECT_NEAR(m5.load(), 1.0 / 1.5, 1e-9);
}

TEST(SimFaultTest, SustainedOverCurrentFaultsTheDriveWithEmcy2310) {
  SimConfig config = FaultConfig();
  config.i2t = {1.0, 0.25};  // X = (2² - 1) x 0.25 s = 0.75 s at 0x6072 = 2000
  Rig rig({}, config);
  rig.StartAll();
  // SC1 (node 1: 300 mN m x 100 = 30 N m rated, URDF effort 60 N m) may give twice its rated
  // torque. EL1 (node 5: 200 mN m x 100 = 20 N m rated) is allowed twice by 0x6072 too, but its
  // joint delivers at most its URDF effort, 18 N m = 900 per mille: the plant's limit, which the
  // drive reports in statusword bit 11 (internal limit active) and 0x6077.
  rig.Sdo(1, 0x6072, 0, 2000, 2);
  rig.Sdo(5, 0x6072, 0, 2000, 2);
  rig.EnableAll();  // SYNC 1..3
  // SC1 at 2000 per mille, EL1 at its rated torque (c: never trips).
  std::vector<int> torque_actual(200, 0);
  double x = 0.0;
  std::uint64_t expected_trip = 0;
  for (std::uint64_t k = 4; k < 120; ++k) {
    rig.Rpdo(1, 0x0F, 2000);
    rig.Rpdo(5, 0x0F, 1000);
    rig.Sync();
    const auto tpdo = rig.After(k, 0x181);
    ASSERT_EQ(tpdo.size(), 1U);
    const auto t = static_cast<std::int16_t>(tpdo[0].data[6] | (tpdo[0].data[7] << 8));
    // The reference integral of docs/simulator.md, over the 0x6077 values on the wire.
    const double r = std::abs(t) / 1000.0;
    x = std::max(0.0, x + (r * r - 1.0) * kT);
    if (expected_trip == 0 && x >= 0.75 * (1 - 1e-12)) expected_trip = k;
    torque_actual[k] = t;
  }
  ASSERT_GT(expected_trip, 0U);
  EXPECT_EQ(torque_actual[6], 2000) << "the joint carries the commanded 60 N m";
  for (std::uint64_t k = 4; k < expected_trip; ++k) EXPECT_TRUE(rig.After(k, 0x81).empty()) << k;
  const auto emcy = rig.After(expected_trip, 0x81);
  ASSERT_EQ(emcy.size(), 1U) << "SYNC " << expected_trip;
  EXPECT_EQ(Hex(emcy[0]), "081#1023030000000000");
  EXPECT_TRUE(IsFault(rig.Statusword(expected_trip + 1, 1)))
      << std::hex << rig.Statusword(expected_trip + 1, 1);
  EXPECT_EQ(torque_actual[expected_trip + 2], 0) << "power stage off";
  // 20 cycles of 2000 per mille reach X after the first TPDO at 2000 (SYNC 5 carries the torque
  // of the cycle after SYNC 4).
  EXPECT_NEAR(static_cast<double>(expected_trip), 5.0 + 0.75 / (3.0 * kT) - 1.0, 1.0);
  for (std::uint64_t k = 4; k < 120; ++k) EXPECT_TRUE(rig.After(k, 0x85).empty());
  EXPECT_TRUE(IsOperationEnabled(rig.Statusword(119, 5)));
  for (std::uint64_t k = 6; k < 120; ++k) {
    const auto el1 = rig.After(k, 0x185);
    ASSERT_EQ(el1.size(), 1U);
    EXPECT_EQ(static_cast<std::int16_t>(el1[0].data[6] | (el1[0].data[7] << 8)), 900)
        << "EL1 delivers its 18 N m effort, not the 20 N m demanded; SYNC " << k;
    EXPECT_NE(rig.Statusword(k, 5) & 0x0800, 0) << "bit 11: the limit is active; SYNC " << k;
    if (k < expected_trip) {
      EXPECT_EQ(rig.Statusword(k, 1) & 0x0800, 0) << "SC1's 60 N m is within its effort";
    }
  }
  EXPECT_EQ(rig.bus().stats().overcurrent_faults, 1U);
}

// ---- 0x6007: the master's heartbeat or commands stop ---------------------------------------

TEST(SimFaultTest, MasterHeartbeatLossAppliesEachDrivesAbortConnectionOption) {
  Rig rig({});
  rig.StartAll();
  // Nodes 3..6 consume the master's heartbeat (node 127, 200 ms); 0x1029:1 = 1 keeps them
  // operational (so their TPDOs show the CiA 402 reaction); 0x6007 = 0, 2, 3, 1.
  const int option[] = {0, 0, 0, 0, 2, 3, 1};
  for (int n = 3; n <= 6; ++n) {
    rig.Sdo(n, 0x1016, 1, (127U << 16) | 200U, 4);
    rig.Sdo(n, 0x1029, 1, 1, 1);
    rig.Sdo(n, 0x6007, 0, static_cast<std::uint32_t>(option[n]), 2);
  }
  std::int64_t last_heartbeat = 0;
  const auto cycle = [&](bool heartbeat) {
    for (int n = 1; n <= 9; ++n) rig.Rpdo(n, 0x0F, 0);
    rig.Sync();
    if (heartbeat) {
      rig.Send(CanFrame::Classic(0x77F, {0x05}));
      last_heartbeat = rig.now();
    }
    rig.Wait(12'500'000);
  };
  rig.EnableAll();
  for (int i = 0; i < 20; ++i) cycle(true);
  const std::uint64_t lost_from = rig.syncs();
  for (int n = 1; n <= 9; ++n) EXPECT_TRUE(IsOperationEnabled(rig.Statusword(lost_from, n)));
  for (int i = 0; i < 40; ++i) cycle(false);  // 0.5 s without the master's heartbeat
  // Each consumer sends EMCY 0x8130 (register 0x11: generic + communication, byte 3 the lost
  // producer 0x7F) 200 ms after the last heartbeat (1 ms timer resolution here).
  for (int n = 3; n <= 6; ++n) {
    int seen = 0;
    for (const Logged& l : rig.log()) {
      if (l.frame.id != 0x80U + static_cast<std::uint32_t>(n) || l.frame.error) continue;
      if (Hex(l.frame) != "08" + std::to_string(n) + "#3081117F00000000") continue;
      ++seen;
      EXPECT_GE(l.time_ns - last_heartbeat, 200'000'000) << "node " << n;
      EXPECT_LE(l.time_ns - last_heartbeat, 202'000'000) << "node " << n;
    }
    EXPECT_EQ(seen, 1) << "node " << n;
  }
  for (const int n : {1, 2, 7, 8, 9}) {
    for (const Logged& l : rig.log()) EXPECT_NE(l.frame.id, 0x80U + n) << "node " << n;
  }
  const std::uint64_t end = rig.syncs();
  EXPECT_TRUE(IsOperationEnabled(rig.Statusword(end, 3))) << "0x6007 = 0: no action";
  EXPECT_TRUE(IsSwitchOnDisabled(rig.Statusword(end, 4))) << "0x6007 = 2: disable voltage";
  EXPECT_TRUE(IsFault(rig.Statusword(end, 6))) << "0x6007 = 1: fault";
  EXPECT_TRUE(IsOperationEnabled(rig.Statusword(end, 1))) << "no consumer";
  // 0x6007 = 3: quick stop (0x605A = 2: quick-stop ramp, then Switch on disabled at standstill;
  // the joint stands still, so both happen between two SYNCs).
  EXPECT_FALSE(IsQuickStopActive(rig.Statusword(lost_from, 5)));
  EXPECT_TRUE(IsSwitchOnDisabled(rig.Statusword(end, 5))) << std::hex << rig.Statusword(end, 5);
}

// Quick stop of a moving joint (controlword 0x0002, 0x605A = 2, the reaction the controller's
// supervisor and 0x6007 = 3 rely on): the brake must bring the joint to standstill, not swing
// it. EL2 (node 6, 20 N m rated, 18 N m URDF effort), driven to over 1 rad/s, then quick-
// stopped; once with the exoskeleton alone (its light forearm: the hardest case for a brake's
// stability) and once with the person strapped in.
TEST(SimFaultTest, QuickStopBringsAMovingJointToStandstillWithoutSwinging) {
  constexpr double kCountsPerRad = 16384.0 * 100.0 / (2.0 * 3.14159265358979323846);
  for (const bool human : {false, true}) {
    SCOPED_TRACE(human ? "person strapped in" : "exoskeleton alone");
    SimConfig config = FaultConfig();
    config.human = human;
    Rig rig({}, config);
    rig.StartAll();
    rig.EnableAll();  // SYNC 1..3
    const auto velocity = [&](std::uint64_t k) {
      const auto f = rig.After(k, 0x286);
      EXPECT_EQ(f.size(), 1U) << "TPDO2 node 6 after SYNC " << k;
      if (f.size() != 1) return 0.0;
      const auto c = static_cast<std::int32_t>(static_cast<std::uint32_t>(f[0].data[0]) |
                                               (static_cast<std::uint32_t>(f[0].data[1]) << 8) |
                                               (static_cast<std::uint32_t>(f[0].data[2]) << 16) |
                                               (static_cast<std::uint32_t>(f[0].data[3]) << 24));
      return c / kCountsPerRad;
    };
    const auto torque_actual = [&](std::uint64_t k) {
      const auto f = rig.After(k, 0x186);
      if (f.size() != 1) return 0;
      return static_cast<int>(static_cast<std::int16_t>(f[0].data[6] | (f[0].data[7] << 8)));
    };
    // Drive EL2 with 150 per mille (3 N m) until it moves faster than 1 rad/s.
    std::uint64_t k = 3;
    while (velocity(k) < 1.0) {
      ASSERT_LT(k, 40U) << "EL2 did not reach 1 rad/s";
      for (int n = 1; n <= 9; ++n) rig.Rpdo(n, 0x0F, n == 6 ? 150 : 0);
      rig.Sync();
      ++k;
    }
    ASSERT_TRUE(IsOperationEnabled(rig.Statusword(k, 6)));
    // Quick stop, latched at the next SYNC; then 40 SYNCs (0.5 s).
    for (int n = 1; n <= 9; ++n) rig.Rpdo(n, n == 6 ? 0x02 : 0x0F, 0);
    rig.Sync();
    const std::uint64_t qs = ++k;
    for (int i = 0; i < 40; ++i) {
      for (int n = 1; n <= 9; ++n) rig.Rpdo(n, n == 6 ? 0x02 : 0x0F, 0);
      rig.Sync();
    }
    // Braking with up to 18 N m (EL2's effort; 0x6072 = 1000 allows 20) against the forearm's
    // inertia (and, strapped in, the person's): measured, standstill at the first SYNC after
    // the latch from 4.6 rad/s (alone) and 3.7 rad/s (strapped in), so the joint's effective
    // inertia is below 18 N m x 12.5 ms / 4.6 rad/s = 0.05 kg m^2. Allowed: 3 SYNCs (37.5 ms),
    // room for twice that inertia and a faster start. The old brake (a velocity gain held over
    // the 12.5 ms cycle) swung the joint between -18 and +15 rad/s and never stood still within
    // 50 SYNCs; this test fails on it within the first few SYNCs.
    // The cycle before SYNC qs still ran the drive's last torque: the brake starts at qs.
    const double v_brake = velocity(qs);
    std::uint64_t disabled = 0;
    int sign_changes = 0;
    int last_sign = 0;
    double last_speed = std::abs(v_brake);
    for (std::uint64_t j = qs; j < qs + 40 && disabled == 0; ++j) {
      const int sw = rig.Statusword(j, 6);
      if (IsSwitchOnDisabled(sw)) {
        disabled = j;
        break;
      }
      EXPECT_TRUE(IsQuickStopActive(sw)) << "SYNC " << j << " statusword 0x" << std::hex << sw;
      // While braking: the speed falls (to 0.05 rad/s, the velocity's resolution and the
      // gravity a still-held joint feels within one sub-step) and the torque does not flip
      // back and forth.
      const double speed = std::abs(velocity(j));
      EXPECT_LE(speed, last_speed + 0.05) << "SYNC " << j;
      last_speed = speed;
      const int t = torque_actual(j);
      const int sign = (t > 0) - (t < 0);
      if (sign != 0 && last_sign != 0 && sign != last_sign) ++sign_changes;
      if (sign != 0) last_sign = sign;
    }
    std::printf(
        "quick stop (%s): %.2f rad/s when the brake began, standstill after %d SYNCs, "
        "0x6077 sign changes %d\n",
        human ? "person strapped in" : "exoskeleton alone", v_brake,
        static_cast<int>(disabled - qs), sign_changes);
    EXPECT_GT(std::abs(v_brake), 1.0) << "the joint was moving when the brake began";
    ASSERT_GT(disabled, 0U) << "never reached Switch on disabled (standstill) within 40 SYNCs";
    EXPECT_LE(disabled - qs, 3U) << "standstill " << (disabled - qs) << " SYNCs after the latch";
    EXPECT_LE(sign_changes, 1) << "0x6077 changed sign " << sign_changes << " times";
  }
}

TEST(SimFaultTest, RpdoTimeoutFaultsTheDriveWithEmcy8250) {
  Rig rig({});
  rig.StartAll();
  rig.Sdo(6, 0x1400, 5, 50, 2);  // RPDO1 event timer 50 ms
  rig.Sdo(6, 0x6007, 0, 1, 2);   // abort connection: fault
  rig.EnableAll();
  for (int i = 0; i < 10; ++i) {
    for (int n = 1; n <= 9; ++n) rig.Rpdo(n, 0x0F, 0);
    rig.Sync();
    rig.Wait(12'500'000);
  }
  const std::uint64_t stop = rig.syncs();
  EXPECT_TRUE(IsOperationEnabled(rig.Statusword(stop, 6)));
  for (int i = 0; i < 10; ++i) {  // SYNCs go on, node 6's RPDO does not
    for (int n = 1; n <= 9; ++n) {
      if (n != 6) rig.Rpdo(n, 0x0F, 0);
    }
    rig.Sync();
    rig.Wait(12'500'000);
  }
  int seen = 0;
  for (const Logged& l : rig.log()) seen += Hex(l.frame) == "086#5082110000000000" ? 1 : 0;
  EXPECT_EQ(seen, 1);
  EXPECT_TRUE(IsFault(rig.Statusword(rig.syncs(), 6)));
  EXPECT_TRUE(IsOperationEnabled(rig.Statusword(rig.syncs(), 5)));
}

}  // namespace
}  // namespace exo::sim::devices

namespace exo::sim::devices {
namespace {

/// The frames of a lock-step run with faults: the same host frames every time.
std::vector<std::string> FaultRun(const std::vector<std::string>& faults) {
  Rig rig(faults);
  rig.StartAll();
  for (const hil::SensorEntry& s : hil::DefaultBusMap().sensors) {
    rig.Send(hil::rft::RobotousRft(s.rft).StartCommand());
  }
  rig.EnableAll();
  for (int k = 0; k < 30; ++k) {
    for (int n = 1; n <= 9; ++n) rig.Rpdo(n, k == 12 ? 0x80 : 0x0F, 0);
    rig.Sync();
  }
  std::vector<std::string> out;
  for (const Logged& l : rig.log()) out.push_back(std::to_string(l.sync) + " " + Hex(l.frame));
  return out;
}

TEST(SimFaultTest, LockStepRunsWithFaultsAreIdenticalFrameForFrame) {
  const std::vector<std::string> faults{"emcy=0x2310:EL2@0.05+0.05", "sensor_garbage:UA@0.1+0.05",
                                        "sensor_stuck:FA@0.05", "no_tpdo:SH1@0.2+0.02"};
  const auto a = FaultRun(faults);
  const auto b = FaultRun(faults);
  ASSERT_GT(a.size(), 30U * 30U);
  EXPECT_TRUE(a == b) << "two runs with the same faults differ";
  // One cycle later is another log (the comparison can fail).
  const auto c = FaultRun({"emcy=0x2310:EL2@0.0625+0.05", "sensor_garbage:UA@0.1+0.05",
                           "sensor_stuck:FA@0.05", "no_tpdo:SH1@0.2+0.02"});
  EXPECT_FALSE(a == c);
}

}  // namespace
}  // namespace exo::sim::devices

// ---- issue 13: RPDO loss, TPDO delay / duplicate / length, reboot, sensors, hard stop, jerk --

namespace exo::sim::devices {
namespace {

std::string ErrorOf(const std::string& s) {
  try {
    ParseFaultSpec(s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(FaultSpecTest, ParsesTheIssue13KindsAndTheirParameters) {
  EXPECT_EQ(ParseFaultSpec("rpdo_loss:EL2@1").kind, FaultKind::kRpdoLoss);
  const FaultSpec d = ParseFaultSpec("tpdo_delay=3:6@1+0.5");
  EXPECT_EQ(d.kind, FaultKind::kTpdoDelay);
  EXPECT_DOUBLE_EQ(d.value, 3.0);
  EXPECT_DOUBLE_EQ(ParseFaultSpec("tpdo_delay:6@1").value, 1.0);  // default: one SYNC
  EXPECT_EQ(ParseFaultSpec("tpdo_duplicate:SH1@1").kind, FaultKind::kTpdoDuplicate);
  EXPECT_DOUBLE_EQ(ParseFaultSpec("tpdo_length=4:WR1@1").value, 4.0);
  EXPECT_DOUBLE_EQ(ParseFaultSpec("tpdo_length=0:WR1@1").value, 0.0);
  const FaultSpec r = ParseFaultSpec("drive_reboot:EL2@1.5");
  EXPECT_EQ(r.kind, FaultKind::kDriveReboot);
  EXPECT_LT(r.duration_s, 0.0);
  EXPECT_DOUBLE_EQ(ParseFaultSpec("hard_stop=-7.5:EL2@1").value, -7.5);
  const FaultSpec j = ParseFaultSpec("jerk=15:EL2@2");
  EXPECT_DOUBLE_EQ(j.value, 15.0);
  EXPECT_DOUBLE_EQ(j.duration_s, kJerkDefaultDurationS);  // 0.1 s unless given
  EXPECT_DOUBLE_EQ(ParseFaultSpec("jerk=15:EL2@2+0.05").duration_s, 0.05);
  EXPECT_DOUBLE_EQ(ParseFaultSpec("sensor_drift=2.5:UA@1").value, 2.5);
  const FaultSpec s = ParseFaultSpec("sensor_swap=UA:FA@1+2");
  EXPECT_EQ(s.kind, FaultKind::kSensorSwap);
  EXPECT_EQ(s.other, "UA");
  EXPECT_EQ(s.target, "FA");
  EXPECT_EQ(TargetKindOf(FaultKind::kJerk), FaultTargetKind::kDrive);
  EXPECT_EQ(TargetKindOf(FaultKind::kSensorSwap), FaultTargetKind::kSensor);
  EXPECT_EQ(ToString(FaultKind::kTpdoLength), "tpdo_length");

  EXPECT_THAT(ErrorOf("rpdo_loss=1:EL2@1"), HasSubstr("only emcy, tpdo_delay, tpdo_length"));
  EXPECT_THAT(ErrorOf("tpdo_delay=0:EL2@1"), HasSubstr("CODE: expected a delay of 1..16 SYNCs"));
  EXPECT_THAT(ErrorOf("tpdo_delay=17:EL2@1"), HasSubstr("got '17'"));
  EXPECT_THAT(ErrorOf("tpdo_delay=1.5:EL2@1"), HasSubstr("CODE: expected a delay"));
  EXPECT_THAT(ErrorOf("tpdo_length:EL2@1"), HasSubstr("tpdo_length needs =CODE: the DLC"));
  EXPECT_THAT(ErrorOf("tpdo_length=9:EL2@1"), HasSubstr("CODE: expected a DLC 0..8, got '9'"));
  EXPECT_THAT(ErrorOf("drive_reboot:EL2@1+1"), HasSubstr("drive_reboot is an event: no DURATION"));
  EXPECT_THAT(ErrorOf("hard_stop:EL2@1"), HasSubstr("hard_stop needs =CODE: the torque"));
  EXPECT_THAT(ErrorOf("hard_stop=0:EL2@1"), HasSubstr("in [-200, 200], not 0, got '0'"));
  EXPECT_THAT(ErrorOf("hard_stop=300:EL2@1"), HasSubstr("got '300'"));
  EXPECT_THAT(ErrorOf("jerk=abc:EL2@1"), HasSubstr("CODE: expected a torque [N m] in [-100, 100]"));
  EXPECT_THAT(ErrorOf("sensor_drift:UA@1"), HasSubstr("sensor_drift needs =CODE: the drift rate"));
  EXPECT_THAT(ErrorOf("sensor_drift=nan:UA@1"), HasSubstr("CODE: expected a rate [N/s]"));
  EXPECT_THAT(ErrorOf("sensor_swap:UA@1"), HasSubstr("sensor_swap needs =CODE: the other"));
  EXPECT_THAT(ErrorOf("sensor_swap=UA:UA@1"), HasSubstr("another sensor than the target"));
  EXPECT_EQ(ErrorOf("sensor_swap=UA:FA@1"), "no error");
  EXPECT_THAT(ErrorOf("emcy=1.5:EL2@1"), HasSubstr("CODE: expected an EMCY error code"));
  for (const char* bad : {"sensor_swap=XX:FA@1", "rpdo_loss:EL9@1"}) {
    try {
      Rig rig({bad});
      ADD_FAILURE() << bad << ": no error";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(std::string("fault '") + bad + "'"));
    }
  }
  // jerk is the person's: the exoskeleton alone refuses it.
  try {
    Rig rig({"jerk=5:EL2@1"});
    ADD_FAILURE() << "jerk without the arm: no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("it needs the arm (human.enabled: true)"));
  }
}

// The drive's own deadline (0x1400:5) is what catches lost commands: rpdo_loss drops node 6's
// RPDO1s before the drive from SYNC 9 on while SYNCs and every other RPDO go on; the drive's
// wall clock here is the rig's (12.5 ms per cycle).
TEST(SimFaultTest, RpdoLossTripsTheDrivesDeadlineAndItsAbortConnectionOption) {
  Rig rig({"rpdo_loss:EL2@0.1"});  // SYNC 9 on
  rig.StartAll();
  rig.Sdo(6, 0x1400, 5, 50, 2);  // RPDO1 deadline 50 ms, as config/can/bus_map.yaml
  rig.Sdo(6, 0x6007, 0, 3, 2);   // abort connection: quick stop (the bring-up's value)
  rig.EnableAll();
  for (int k = 4; k <= 20; ++k) {
    for (int n = 1; n <= 9; ++n) rig.Rpdo(n, 0x0F, 0);
    rig.Sync();
    rig.Wait(12'500'000);
  }
  // The last RPDO1 node 6 took: the one before SYNC 9; every later one was dropped.
  std::int64_t last_taken = -1;
  std::int64_t emcy_at = -1;
  std::uint64_t emcy_sync = 0;
  int emcys = 0;
  for (const Logged& l : rig.log()) {
    if (l.frame.id == 0x206 && l.sync < 9) last_taken = l.time_ns;
    if (Hex(l.frame) == "086#5082110000000000") {
      ++emcys;
      emcy_at = l.time_ns;
      emcy_sync = l.sync;
    }
  }
  ASSERT_EQ(emcys, 1);
  ASSERT_GE(last_taken, 0);
  // 50 ms after the last RPDO1 it took, within the rig's 1 ms timer steps.
  EXPECT_GT(emcy_at - last_taken, 50'000'000);
  EXPECT_LE(emcy_at - last_taken, 52'000'000);
  EXPECT_EQ(emcy_sync, 12U);  // 4 cycles after the last command
  EXPECT_TRUE(IsOperationEnabled(rig.Statusword(12, 6)));
  const int after = rig.Statusword(13, 6);
  EXPECT_TRUE(IsSwitchOnDisabled(after) || IsQuickStopActive(after)) << std::hex << after;
  EXPECT_TRUE(IsSwitchOnDisabled(rig.Statusword(20, 6))) << std::hex << rig.Statusword(20, 6);
  for (int n = 1; n <= 9; ++n) {
    if (n != 6) {
      EXPECT_TRUE(IsOperationEnabled(rig.Statusword(20, n))) << "node " << n;
    }
  }
  EXPECT_EQ(rig.After(15, 0x186).size(), 1U);  // it still answers: not a silent drive
  EXPECT_EQ(rig.bus().drive(5).stats().rpdo_timeouts, 1U);
  EXPECT_EQ(rig.bus().stats().rpdos_dropped, 11U);  // those sent before SYNCs 10..20
}

// rpdo_loss on a bus: a master that sends SYNC but no RPDOs; every drive's own deadline trips.
TEST(SimFaultTest, RpdoLossOnABusReachesEveryDrive) {
  Rig rig({"rpdo_loss:vcan0@0.1"});
  rig.StartAll();
  for (int n = 1; n <= 9; ++n) {
    rig.Sdo(n, 0x1400, 5, 50, 2);
    rig.Sdo(n, 0x6007, 0, 3, 2);
  }
  rig.EnableAll();
  for (int k = 4; k <= 20; ++k) {
    for (int n = 1; n <= 9; ++n) rig.Rpdo(n, 0x0F, 0);
    rig.Sync();
    rig.Wait(12'500'000);
  }
  for (int n = 1; n <= 9; ++n) {
    EXPECT_EQ(rig.bus().drive(static_cast<std::size_t>(n - 1)).stats().rpdo_timeouts, 1U)
        << "node " << n;
    EXPECT_FALSE(IsOperationEnabled(rig.Statusword(20, n))) << "node " << n;
  }
  EXPECT_EQ(rig.bus().stats().rpdos_dropped, 9U * 11U);
}

/// Node `id`'s frames after each SYNC 1..`syncs` of a run with `faults` while EL2 is driven
/// (so its TPDOs change every SYNC), as text.
std::vector<std::vector<std::string>> TpdoRun(const std::vector<std::string>& faults,
                                              std::uint32_t id, int syncs) {
  Rig rig(faults);
  rig.StartAll();
  rig.EnableAll();
  for (int k = 4; k <= syncs; ++k) {
    for (int n = 1; n <= 9; ++n) rig.Rpdo(n, 0x0F, n == 6 || n == 3 || n == 7 ? 100 : 0);
    rig.Sync();
  }
  std::vector<std::vector<std::string>> out(static_cast<std::size_t>(syncs) + 1);
  for (std::uint64_t k = 1; k <= static_cast<std::uint64_t>(syncs); ++k) {
    for (const CanFrame& f : rig.After(k, id)) out[k].push_back(Hex(f));
  }
  return out;
}

TEST(SimFaultTest, TpdoDelayDuplicateAndLengthChangeOnlyThoseFrames) {
  const std::vector<std::string> faults{"tpdo_delay=2:EL2@0.1+0.05", "tpdo_duplicate:SH1@0.1+0.05",
                                        "tpdo_length=4:WR1@0.1+0.05"};  // SYNC 9 .. 12
  const auto ref6 = TpdoRun({}, 0x186, 16);
  const auto got6 = TpdoRun(faults, 0x186, 16);
  for (int k = 1; k <= 16; ++k) ASSERT_EQ(ref6[k].size(), 1U) << "reference SYNC " << k;
  EXPECT_NE(ref6[9], ref6[10]) << "EL2 moves: its TPDO1 changes every SYNC";
  for (int k = 1; k <= 8; ++k) EXPECT_EQ(got6[k], ref6[k]) << "SYNC " << k;
  EXPECT_TRUE(got6[9].empty());
  EXPECT_TRUE(got6[10].empty());
  EXPECT_EQ(got6[11], ref6[9]);  // the TPDO1 of SYNC 9, two SYNCs late
  EXPECT_EQ(got6[12], ref6[10]);
  // SYNC 13, the delay over: the held TPDO1s of SYNC 11 and 12, then SYNC 13's own.
  EXPECT_EQ(got6[13], (std::vector<std::string>{ref6[11][0], ref6[12][0], ref6[13][0]}));
  for (int k = 14; k <= 16; ++k) EXPECT_EQ(got6[k], ref6[k]) << "SYNC " << k;

  const auto ref3 = TpdoRun({}, 0x183, 14);
  const auto got3 = TpdoRun(faults, 0x183, 14);
  for (int k = 1; k <= 14; ++k) {
    const bool on = k >= 9 && k <= 12;
    ASSERT_EQ(got3[k].size(), on ? 2U : 1U) << "SYNC " << k;
    EXPECT_EQ(got3[k][0], ref3[k][0]);
    if (on) {
      EXPECT_EQ(got3[k][1], ref3[k][0]) << "the same bytes twice";
    }
  }
  const auto ref7 = TpdoRun({}, 0x187, 14);
  const auto got7 = TpdoRun(faults, 0x187, 14);
  for (int k = 1; k <= 14; ++k) {
    const bool on = k >= 9 && k <= 12;
    ASSERT_EQ(got7[k].size(), 1U);
    // candump text: "187#" + 2 hex digits per byte; DLC 4 keeps the statusword and half of
    // the position.
    EXPECT_EQ(got7[k][0], on ? ref7[k][0].substr(0, 4 + 8) : ref7[k][0]) << "SYNC " << k;
    EXPECT_EQ(ref7[k][0].size(), 4U + 16U);
  }
}

TEST(SimFaultTest, DriveRebootBootsUpWithThePowerOnDictionaryMidRun) {
  Rig rig({"drive_reboot:EL2@0.1"});  // SYNC 9
  rig.StartAll();
  rig.Sdo(6, 0x1017, 0, 20, 2);  // heartbeat 20 ms (EDS power-on: 0)
  rig.Sdo(6, 0x6007, 0, 3, 2);   // the bring-up's value (EDS power-on: 1)
  rig.Sdo(6, 0x1400, 5, 50, 2);  // RPDO1 deadline (EDS power-on: 0)
  rig.EnableAll();
  for (int k = 4; k <= 14; ++k) {
    for (int n = 1; n <= 9; ++n) rig.Rpdo(n, 0x0F, 0);
    rig.Sync();
  }
  // SYNC 9: the boot-up frame, then no PDO of node 6 (pre-operational) while the others answer.
  EXPECT_EQ(rig.After(9, 0x706).size(), 1U);
  EXPECT_EQ(Hex(rig.After(9, 0x706).at(0)), "706#00");
  EXPECT_TRUE(IsOperationEnabled(rig.Statusword(8, 6)));
  for (std::uint64_t k = 9; k <= 14; ++k) {
    EXPECT_TRUE(rig.After(k, 0x186).empty()) << "SYNC " << k;
    EXPECT_TRUE(IsOperationEnabled(rig.Statusword(k, 5))) << "SYNC " << k;
  }
  EXPECT_EQ(rig.bus().stats().drive_reboots, 1U);
  hil::canopen::ObjectDictionary& od = rig.bus().drive(5).od();
  EXPECT_EQ(od.Get<std::uint16_t>(0x1017, 0).value_or(99), 0);
  EXPECT_EQ(od.Get<std::int16_t>(0x6007, 0).value_or(99), 1);
  EXPECT_EQ(od.Get<std::uint16_t>(0x1400, 5).value_or(99), 0);
  EXPECT_EQ(od.Get<std::uint32_t>(0x6076, 0).value_or(0), 200U);  // stored as power-on value
  EXPECT_TRUE(IsSwitchOnDisabled(rig.bus().drive(5).Statusword()));
  EXPECT_EQ(rig.bus().drive(5).LastCommand().function, hil::cia402::DriveFunction::kOff);
  // The master can bring it back: configure it again (CST), NMT start, then the walk.
  rig.Sdo(6, 0x6060, 0, 10, 1);
  rig.Send(CanFrame::Classic(0x000, {0x01, 0x06}));
  for (const int cw : {0x06, 0x07, 0x0F}) {
    for (int n = 1; n <= 9; ++n) rig.Rpdo(n, cw, 0);
    rig.Sync();
  }
  EXPECT_TRUE(IsOperationEnabled(rig.Statusword(rig.syncs(), 6)));
}

TEST(SimFaultTest, SensorDriftRampsTheForceBiasAndSwapExchangesTheIds) {
  // HA drifts fast from the start (a marker), UA at 20 N/s from SYNC 9; FA and HA swap their
  // ids for SYNC 9 .. 12.
  Rig rig({"sensor_drift=100:HA@0", "sensor_drift=20:UA@0.1", "sensor_swap=HA:FA@0.1+0.05"});
  const hil::BusMap& map = hil::DefaultBusMap();
  const hil::SensorEntry& ua = map.sensors[0];
  const hil::SensorEntry& fa = map.sensors[1];
  const hil::SensorEntry& ha = map.sensors[2];
  for (const hil::SensorEntry& s : map.sensors) {
    rig.Send(hil::rft::RobotousRft(s.rft).StartCommand());
  }
  for (int k = 1; k <= 240; ++k) rig.Sync();
  // UA: Fx, Fy, Fz = 20 N/s x (time since the onset) + noise (0.05 N std; 0.3 N = 6 sigma, plus
  // the 1 ms sample-and-hold: 0.02 N); torques untouched. The reading of SYNC k is the state at
  // (k - 1) T; the onset at SYNC 9 is simulated time 8 T.
  for (std::uint64_t k = 8; k <= 60; ++k) {
    const Decoded d = DecodeAfter(rig, k, ua);
    ASSERT_TRUE(d.ok) << "SYNC " << k;
    const double want = k <= 9 ? 0.0 : 20.0 * static_cast<double>(k - 9) * kT;
    for (std::size_t a = 0; a < 3; ++a) {
      EXPECT_NEAR(d.reading.wrench[a], want, 0.3) << "SYNC " << k << " axis " << a;
    }
    for (std::size_t a = 3; a < 6; ++a) EXPECT_NEAR(d.reading.wrench[a], 0.0, 0.05);
  }
  // At 50 N (2.5 s = 200 cycles after the onset) the sensor saturates and flags it.
  const Decoded sat = DecodeAfter(rig, 230, ua);
  ASSERT_TRUE(sat.ok);
  EXPECT_DOUBLE_EQ(sat.reading.wrench[0], 50.0);
  EXPECT_EQ(sat.reading.overload_mask & 0x07, 0x07);
  EXPECT_NEAR(rig.bus().sensor(0).drift_n(), 20.0 * (240 - 8) * kT, 1e-9);  // t = 240 T
  // Swap: HA's ramp (about 100 N/s x t) on FA's ids during SYNC 9 .. 12, FA's zero on HA's.
  for (std::uint64_t k = 6; k <= 15; ++k) {
    const bool on = k >= 9 && k <= 12;
    const Decoded on_fa = DecodeAfter(rig, k, fa);
    const Decoded on_ha = DecodeAfter(rig, k, ha);
    ASSERT_TRUE(on_fa.ok && on_ha.ok) << "SYNC " << k;
    const double ramp = 100.0 * static_cast<double>(k - 1) * kT;
    EXPECT_NEAR(on_fa.reading.wrench[0], on ? ramp : 0.0, 0.3) << "SYNC " << k;
    EXPECT_NEAR(on_ha.reading.wrench[0], on ? 0.0 : ramp, 0.3) << "SYNC " << k;
  }
}

/// Node n's joint position [rad] in its TPDO1 after SYNC k (bus map scaling: 16384 counts x
/// 100); NaN when there is none.
double Position(const Rig& rig, std::uint64_t k, int node = 6) {
  const auto f = rig.After(k, 0x180 + static_cast<std::uint32_t>(node));
  if (f.size() != 1) return std::nan("");
  const auto c = static_cast<std::int32_t>(static_cast<std::uint32_t>(f[0].data[2]) |
                                           static_cast<std::uint32_t>(f[0].data[3]) << 8U |
                                           static_cast<std::uint32_t>(f[0].data[4]) << 16U |
                                           static_cast<std::uint32_t>(f[0].data[5]) << 24U);
  return static_cast<double>(c) * 2.0 * M_PI / (16384.0 * 100.0);
}

TEST(SimFaultTest, HardStopTorqueDrivesTheJointIntoItsStopAndNoFurther) {
  // EL2's URDF limits: [-0.0873, 2.7053] rad. 5 N m upwards from SYNC 9, the drives enabled at
  // zero torque: the joint ends on its upper stop; -5 N m on EL1 ends on EL1's lower stop.
  constexpr double kEl2Upper = 2.70526034059121;
  Rig rig({"hard_stop=5:EL2@0.1", "hard_stop=-5:EL1@0.1"});
  rig.StartAll();
  rig.EnableAll();
  for (int k = 4; k <= 240; ++k) {
    for (int n = 1; n <= 9; ++n) rig.Rpdo(n, 0x0F, 0);
    rig.Sync();
  }
  EXPECT_NEAR(Position(rig, 8), 0.0, 1e-3) << "at rest before the fault";
  double most = -10.0;
  for (std::uint64_t k = 9; k <= 240; ++k) most = std::max(most, Position(rig, k));
  EXPECT_NEAR(Position(rig, 240), kEl2Upper, 0.005) << "on its stop";
  EXPECT_LE(most, kEl2Upper + 0.01) << "the stop holds";
  EXPECT_NEAR(Position(rig, 240, 5), -3.31612557878923, 0.005) << "EL1 on its lower stop";
}

TEST(SimFaultTest, JerkIsThePersonsTorquePulseAtTheElbow) {
  SimConfig with_arm = FaultConfig();
  // Strapped in from t = 0: the jerk reaches the exoskeleton through the straps, which the
  // donning phase (straps.attach_s) would leave open at its SYNC.
  with_arm.strap_engagement = StrapEngagement{};
  with_arm.human = true;
  const auto run = [&](const std::vector<std::string>& faults) {
    Rig rig(faults, with_arm);
    rig.StartAll();
    rig.EnableAll();
    for (int k = 4; k <= 60; ++k) {
      for (int n = 1; n <= 9; ++n) rig.Rpdo(n, 0x0F, 0);
      rig.Sync();
    }
    std::vector<double> q;
    for (std::uint64_t k = 1; k <= 60; ++k) q.push_back(Position(rig, k));
    return q;
  };
  const auto ref = run({});
  const auto got = run({"jerk=10:EL2@0.3"});  // SYNC 25 .. 32 (0.1 s)
  for (std::size_t k = 0; k < 25; ++k) EXPECT_EQ(got[k], ref[k]) << "SYNC " << k + 1;
  // 10 N m for 0.1 s flexes the elbow: the strapped exoskeleton's EL2 follows.
  EXPECT_GT(got[33] - ref[33], 0.05) << "EL2 at SYNC 34: " << got[33] << " vs " << ref[33];
}

}  // namespace
}  // namespace exo::sim::devices

namespace exo::sim::devices {
namespace {

// The master dies (no SYNC, no RPDO, no heartbeat) while EL2 is driven with 150 per mille: the
// physics goes on on the simulator's own clock (sim_bus.hpp "Master loss"), so the stale torque
// moves the joint until EL2's heartbeat consumer (300 ms) makes 0x6007 = 3 brake it; no TPDO is
// sent without SYNC. References: the clock (cycles = elapsed / T), the protocol's EMCY bytes,
// the statusword masks, and the joint's own motion.
TEST(SimMasterLossTest, PhysicsRunsOnItsOwnClockAndTheDrivesReactOnAMovingArm) {
  Rig rig({});
  rig.StartAll();
  rig.Sdo(6, 0x1016, 1, (127U << 16) | 300U, 4);  // consume the master's heartbeat, 300 ms
  rig.Sdo(6, 0x1029, 1, 1, 1);                    // stay operational: the state shows in SDO
  rig.Sdo(6, 0x6007, 0, 3, 2);                    // abort connection: quick stop
  std::int64_t last_heartbeat = 0;
  rig.EnableAll();
  for (int i = 0; i < 4; ++i) {
    for (int n = 1; n <= 9; ++n) rig.Rpdo(n, 0x0F, n == 6 ? 150 : 0);
    rig.Sync();
    rig.Send(CanFrame::Classic(0x77F, {0x05}));
    last_heartbeat = rig.now();
    rig.Wait(12'500'000);
  }
  // A lock-step master waiting 500 ms for a late frame: no SYNC, but its heartbeat every 100 ms
  // shows it is there, so the physics waits (no cycle runs without SYNC).
  for (int i = 0; i < 5; ++i) {
    rig.Wait(100'000'000);
    rig.Send(CanFrame::Classic(0x77F, {0x05}));
    last_heartbeat = rig.now();
  }
  EXPECT_FALSE(rig.bus().SyncLost());
  EXPECT_EQ(rig.bus().stats().cycles_without_sync, 0U) << "a waiting master is not a lost one";
  // One more SYNC closes the last cycle; then the master is gone.
  for (int n = 1; n <= 9; ++n) rig.Rpdo(n, 0x0F, n == 6 ? 150 : 0);
  rig.Sync();
  const std::int64_t last_sync = rig.now();
  const std::uint64_t cycles = rig.bus().stats().cycles;
  const JointDriveModel& el2 = rig.bus().world().drive(rig.bus().world().exo().JointIndex("EL2"));
  const double q0 = el2.position_rad();
  const std::size_t frames_before = rig.log().size();
  double peak_speed = 0.0;
  bool lost_before_window = false;
  for (int ms = 1; ms <= 1000; ++ms) {
    rig.Pump(1'000'000);
    if (ms < 200) lost_before_window = lost_before_window || rig.bus().SyncLost();
    peak_speed = std::max(peak_speed, std::abs(el2.velocity_rad_s()));
  }
  const SimBusStats& st = rig.bus().stats();
  EXPECT_FALSE(lost_before_window) << "declared lost within master_loss_periods (16 x 12.5 ms)";
  EXPECT_TRUE(rig.bus().SyncLost());
  EXPECT_EQ(st.master_losses, 1U);
  EXPECT_EQ(st.cycles, cycles) << "cycles closed by SYNC do not count the lost ones";
  // One cycle per 12.5 ms from the last SYNC on, the catch-up included: floor(1000 / 12.5).
  const auto expected = static_cast<std::uint64_t>((rig.now() - last_sync) / 12'500'000);
  EXPECT_EQ(st.cycles_without_sync, expected);
  EXPECT_EQ(st.early_reactions, 0U);
  // Nothing synchronous went out without SYNC; the EMCY 0x8130 did, 300 ms after the last
  // heartbeat (1 ms timer resolution here).
  int emcy = 0;
  for (std::size_t i = frames_before; i < rig.log().size(); ++i) {
    const Logged& l = rig.log()[i];
    EXPECT_FALSE(!l.frame.error && l.frame.id >= 0x180 && l.frame.id < 0x500)
        << "TPDO without SYNC: " << Hex(l.frame);
    if (Hex(l.frame) == "086#3081117F00000000") {
      ++emcy;
      EXPECT_GE(l.time_ns - last_heartbeat, 300'000'000);
      EXPECT_LE(l.time_ns - last_heartbeat, 302'000'000);
    }
  }
  EXPECT_EQ(emcy, 1);
  // The stale 3 N m moved the joint (the old simulator froze it: q - q0 = 0, speed 0) and the
  // brake then stopped it: the quick stop completes only at standstill (Switch on disabled,
  // 0x605A = 2), here read from the drive as an SDO upload would.
  std::printf("master loss: EL2 moved %.3f rad, peak %.2f rad/s, %llu cycles without SYNC\n",
              el2.position_rad() - q0, peak_speed,
              static_cast<unsigned long long>(st.cycles_without_sync));
  EXPECT_GT(std::abs(el2.position_rad() - q0), 0.05);
  EXPECT_GT(peak_speed, 0.5);
  EXPECT_TRUE(IsSwitchOnDisabled(rig.bus().drive(5).Statusword()))
      << std::hex << rig.bus().drive(5).Statusword();
  EXPECT_TRUE(IsOperationEnabled(rig.bus().drive(0).Statusword())) << "no consumer on node 1";

  // The master is back: its SYNC closes a cycle and ends the loss.
  rig.Sync();
  EXPECT_FALSE(rig.bus().SyncLost());
  EXPECT_EQ(rig.bus().stats().cycles, cycles + 1);
  EXPECT_EQ(rig.bus().cycles_since_sync(), 0U);
}

// A sync_loss fault keeps the SYNCs on the wire from the devices: no TPDO answers them, and the
// physics runs on its own clock once master_loss_periods have passed.
TEST(SimMasterLossTest, SyncLossFaultKeepsSyncFromTheDevices) {
  Rig rig({"sync_loss:vcan0@0.05"});  // from the 5th SYNC on the wire
  rig.StartAll();
  rig.EnableAll();  // SYNC 1..3
  for (int i = 0; i < 30; ++i) {
    for (int n = 1; n <= 9; ++n) rig.Rpdo(n, 0x0F, 0);
    rig.Sync();
    rig.Wait(12'500'000);
  }
  EXPECT_EQ(rig.bus().stats().cycles, 4U);
  EXPECT_EQ(rig.bus().stats().syncs_dropped, 29U);
  EXPECT_EQ(rig.After(4, 0x181).size(), 1U) << "SYNC 4 answered";
  EXPECT_EQ(rig.After(5, 0x181).size(), 0U) << "SYNC 5 dropped";
  EXPECT_EQ(rig.After(20, 0x181).size(), 0U);
  EXPECT_TRUE(rig.bus().SyncLost());
  EXPECT_GT(rig.bus().stats().cycles_without_sync, 0U);
}

}  // namespace
}  // namespace exo::sim::devices

namespace exo::sim::devices {
namespace {

// Mixed HIL: WR3 (node 9) marked hardware. The host plays the real drive: after each SYNC it
// sends node 9's TPDO1 (statusword, position, torque) and TPDO2 (velocity) with a motion of its
// own, q = 0.2 + 0.5 t. exo-sim sends nothing for node 9 and its simulated WR3 follows the
// measured position, extrapolated with the measured velocity (reference: the motion itself).
TEST(SimMixedHilTest, HardwareDriveIsNotEmulatedAndItsJointFollowsItsTpdos) {
  constexpr double kCountsPerRad = 16384.0 * 100.0 / (2.0 * 3.14159265358979323846);
  SimConfig config = FaultConfig();
  config.hardware_drives = {"WR3"};
  Rig rig({}, config);
  const std::size_t wr3 = 8;
  ASSERT_TRUE(rig.bus().IsHardware(wr3));
  EXPECT_FALSE(rig.bus().IsHardware(5));
  const int joint = rig.bus().world().exo().JointIndex("WR3");
  const auto put32 = [](std::vector<std::uint8_t>& b, std::int32_t v) {
    const auto u = static_cast<std::uint32_t>(v);
    for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(u >> (8 * i)));
  };
  const auto real_drive_answers = [&](double t) {
    std::vector<std::uint8_t> tpdo1{0x37, 0x12};  // Operation enabled
    put32(tpdo1, static_cast<std::int32_t>(std::lround((0.2 + 0.5 * t) * kCountsPerRad)));
    tpdo1.push_back(0);
    tpdo1.push_back(0);
    std::vector<std::uint8_t> tpdo2;
    put32(tpdo2, static_cast<std::int32_t>(std::lround(0.5 * kCountsPerRad)));
    rig.Send(CanFrame::Classic(0x189, tpdo1));
    rig.Send(CanFrame::Classic(0x289, tpdo2));
  };
  // The bring-up of the emulated drives; node 9's would be answered by the real drive.
  for (int n = 1; n <= 8; ++n) rig.Sdo(n, 0x6060, 0, 10, 1);
  rig.Send(CanFrame::Classic(0x000, {0x01, 0x00}));
  double worst = 0.0;
  for (int k = 0; k < 40; ++k) {
    const double t_sync = rig.bus().world().time_s();
    rig.Sync();
    real_drive_answers(t_sync);
    if (k >= 2) {
      // Stepped at this SYNC from the sample of the one before, extrapolated to the world's time.
      const double t = rig.bus().world().time_s();
      worst = std::max(worst,
                       std::abs(rig.bus().world().drive(joint).position_rad() - (0.2 + 0.5 * t)));
    }
  }
  // The joint is set before every sub-step and then moves freely for one sub-step (0.96 ms):
  // within the encoder's resolution (3.8e-6 rad) plus what gravity and the straps add in one
  // sub-step (well under 1e-3 rad).
  EXPECT_LT(worst, 1e-3) << "WR3 does not follow the measured position";
  const HardwareDriveSample& s = rig.bus().hardware_sample(wr3);
  EXPECT_EQ(s.tpdos, 80U);
  EXPECT_NEAR(s.velocity_rad_s, 0.5, 1e-5);
  for (const Logged& l : rig.log()) {
    if (l.frame.error) continue;
    // Every frame of node 9 on the bus came from the host (the real drive), none from exo-sim:
    // the only ones are the host's 0x189/0x289, no boot-up 0x709, no SDO answer 0x589.
    EXPECT_NE(l.frame.id, 0x709U);
    EXPECT_NE(l.frame.id, 0x589U);
  }
  // Faults cannot be injected into a drive exo-sim does not emulate.
  EXPECT_THROW(rig.bus().SetFaults({ParseFaultSpec("emcy:WR3@1")}), std::invalid_argument);
  SimConfig unknown = FaultConfig();
  unknown.hardware_drives = {"XX9"};
  try {
    Rig bad({}, unknown);
    ADD_FAILURE() << "an unknown hardware drive was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("hardware drive 'XX9'"));
  }
}

}  // namespace
}  // namespace exo::sim::devices
