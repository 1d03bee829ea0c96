// The simulator's devices on the bus: drive plant scaling, the RFT sensor device, bus-load
// arithmetic, the SYNC barrier of several buses, lock-step determinism with a real CANopen
// master (canopen::Master + DriveBringup) on a VirtualBus, the one-cycle delay of the time
// model, ground truth, and configuration errors that name the key.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "capture_sink.hpp"
#include "exo/hil/candump_log.hpp"
#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/canopen/master.hpp"
#include "exo/hil/drive_bringup.hpp"
#include "exo/hil/rft/robotous_rft.hpp"
#include "exo/hil/virtual_bus.hpp"
#include "exo/model/exoskeleton_config.hpp"
#include "exo/sim/devices/bus_load.hpp"
#include "exo/sim/devices/sim_session.hpp"

namespace exo::sim::devices {
namespace {

using hil::CanFrame;
using test::CaptureSink;
using ::testing::AllOf;
using ::testing::HasSubstr;

std::string SourcePath(const std::string& relative) {
  return std::string(EXO_SOURCE_DIR) + "/" + relative;
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("exo_simbus_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// ---- bus load -------------------------------------------------------------------------------

TEST(BusLoadTest, WorstCaseBitsMatchTheProtocolTable) {
  // docs/protocol.md section 10 / canopen-facts.md: 55, 65, 95, 135 bits.
  EXPECT_EQ(WorstCaseFrameBits(CanFrame::Classic(0x80, {})), 55U);
  EXPECT_EQ(WorstCaseFrameBits(CanFrame::Classic(0x701, {0x05})), 65U);
  EXPECT_EQ(WorstCaseFrameBits(CanFrame::Classic(0x201, {1, 2, 3, 4})), 95U);
  EXPECT_EQ(WorstCaseFrameBits(CanFrame::Classic(0x181, {1, 2, 3, 4, 5, 6, 7, 8})), 135U);
  EXPECT_EQ(NominalFrameBits(CanFrame::Classic(0x181, {1, 2, 3, 4, 5, 6, 7, 8})), 111U);
  // 29-bit id, 8 bytes: 67 + 64 = 131 nominal, + floor(117 / 4) = 29 stuff bits.
  EXPECT_EQ(WorstCaseFrameBits(CanFrame::Classic(0x1234567, {1, 2, 3, 4, 5, 6, 7, 8}, true)), 160U);
  CanFrame err;
  err.error = true;
  EXPECT_EQ(WorstCaseFrameBits(err), 0U);
}

TEST(BusLoadTest, OneDefaultCycleAt80HzIsThirtyPercent) {
  // The protocol's cycle: SYNC, 9 RPDO1 (4 B), 9 TPDO1 (8 B), 9 TPDO2 (4 B), 6 sensor frames
  // (8 B) = 3790 bits; 80 cycles in one second -> 303 200 bit/s = 30.3 % of 1 Mbit/s.
  BusLoadMeter m;
  m.Roll(0);
  for (int c = 0; c < 80; ++c) {
    m.Add(CanFrame::Classic(0x80, {}));
    for (int i = 0; i < 9; ++i) m.Add(CanFrame::Classic(0x201, {0, 0, 0, 0}));
    for (int i = 0; i < 9; ++i) m.Add(CanFrame::Classic(0x181, {0, 0, 0, 0, 0, 0, 0, 0}));
    for (int i = 0; i < 9; ++i) m.Add(CanFrame::Classic(0x281, {0, 0, 0, 0}));
    for (int i = 0; i < 6; ++i) m.Add(CanFrame::Classic(0xF1, {0, 0, 0, 0, 0, 0, 0, 0}));
  }
  const BusLoadWindow w = m.Roll(1'000'000'000);
  EXPECT_EQ(w.worst_bits, 303'200U);
  EXPECT_DOUBLE_EQ(w.WorstCaseLoad(1'000'000), 0.3032);
  EXPECT_EQ(m.Roll(2'000'000'000).frames, 0U);
}

// ---- drive plant ----------------------------------------------------------------------------

TEST(SimDrivePlantTest, ScalesTorqueThroughTheGearAndQuantisesTheEncoder) {
  SceneParams p;
  p.world.friction = false;
  SimWorld world(*model::LoadConfiguredExoskeleton(SourcePath("config/exoskeleton.yaml")), nullptr,
                 p);
  const hil::BusMap map = hil::DefaultBusMap();
  const hil::DriveEntry& el2 = *map.FindDrive(6);  // EL2, 200 mN m, gear 100
  const int j = world.exo().JointIndex("EL2");
  SimDrivePlant plant(DriveScaling::FromEntry(el2), world.drive(j));
  std::array<double, 9> q{};
  std::array<double, 9> qd{};
  q[static_cast<std::size_t>(j)] = 0.5;
  qd[static_cast<std::size_t>(j)] = -0.25;
  EXPECT_TRUE(world.SetExoState(q, qd));
  hil::cia402::PlantState st;
  plant.OnSync({hil::cia402::DriveFunction::kFollowTarget, 500}, st);
  // 500 per mille x 0.2 N m x 100 = 10 N m at the joint.
  EXPECT_DOUBLE_EQ(world.drive(j).command_nm(), 10.0);
  // 1 638 400 counts per joint revolution: 0.5 rad -> 130 379.7 -> 130 380 counts.
  const double cpr = 16384.0 * 100.0 / (2.0 * std::numbers::pi);
  EXPECT_EQ(st.position_counts, static_cast<std::int32_t>(std::lround(0.5 * cpr)));
  EXPECT_EQ(st.velocity_counts_s, static_cast<std::int32_t>(std::lround(-0.25 * cpr)));
  EXPECT_EQ(st.torque_per_mille, 0);  // produced during the cycle before: nothing yet
  plant.OnSync({hil::cia402::DriveFunction::kOff, 700}, st);
  EXPECT_EQ(st.torque_per_mille, 500);                 // the 10 N m of the last cycle
  EXPECT_DOUBLE_EQ(world.drive(j).command_nm(), 0.0);  // power stage off: no torque
  plant.OnSync({hil::cia402::DriveFunction::kFollowTarget, -1000}, st);
  plant.SetPowered(false);
  EXPECT_DOUBLE_EQ(world.drive(j).command_nm(), 0.0);
  EXPECT_EQ(plant.stats().powered_off, 1U);
}

// The holding brake (docs/simulator.md "Holding brake") holds EL2 against gravity while the
// drive is not enabled, reports no motor torque, and lets the joint go once the drive holds it;
// the same joint without a brake falls.
TEST(SimDrivePlantTest, HoldingBrakeHoldsTheJointUntilTheDriveIsEnabled) {
  const auto exo = model::LoadConfiguredExoskeleton(SourcePath("config/exoskeleton.yaml"));
  const hil::BusMap map = hil::DefaultBusMap();
  const hil::DriveEntry& el2 = *map.FindDrive(6);  // EL2
  // Over 0.3 s (the walk takes 0.05 s) starting at rest at 0.5 rad, where gravity pulls EL2.
  const auto fall = [&](bool brake, bool enable) {
    SceneParams p;
    p.world.sub_step_s = 0.00125;  // 10 sub-steps per 12.5 ms cycle
    SimWorld world(*exo, nullptr, p);
    const int j = world.exo().JointIndex("EL2");
    JointDriveModel& drive = world.drive(j);
    SimDrivePlant plant(DriveScaling::FromEntry(el2), drive,
                        brake ? drive.params().torque_limit_nm : 0.0);
    for (int k = 0; k < 9; ++k) {  // the other joints held, so that EL2 alone is on trial
      if (k != j) world.drive(k).SetHoldingBrake(world.drive(k).params().torque_limit_nm);
    }
    std::array<double, 9> q{};
    std::array<double, 9> qd{};
    q[static_cast<std::size_t>(j)] = 0.5;
    EXPECT_TRUE(world.SetExoState(q, qd));
    hil::cia402::PlantState st;
    hil::cia402::PlantCommand off{hil::cia402::DriveFunction::kOff, 0, true};
    hil::cia402::PlantCommand enabled{hil::cia402::DriveFunction::kFollowTarget, 0, false};
    double worst_torque = 0.0;
    for (int sync = 0; sync < 24; ++sync) {  // 24 x 12.5 ms
      plant.OnSync(enable ? enabled : off, st);
      worst_torque = std::max(worst_torque, std::abs(static_cast<double>(st.torque_per_mille)));
      world.Step(10);
    }
    EXPECT_EQ(worst_torque, 0.0) << "0x6077: the brake is not the motor";
    return std::abs(drive.position_rad() - 0.5);
  };
  const double held = fall(true, false);
  const double unbraked = fall(false, false);
  const double released = fall(true, true);
  std::printf("[ figures ] EL2 after 0.3 s: braked %.2e rad, unbraked %.3f rad, released %.3f\n",
              held, unbraked, released);
  // Held: the constraint's anchor pull-back leaves creep at the solver's tolerance, far below
  // one encoder count (3.8e-6 rad); without the brake, friction (3 % of the effort) does not
  // hold the forearm's gravity torque and EL2 falls by tenths of a radian.
  EXPECT_LT(held, 4e-6);
  EXPECT_GT(unbraked, 0.05);
  EXPECT_GT(released, 0.05) << "released once the drive is enabled (and commands 0 here)";
}

// ---- sensor ---------------------------------------------------------------------------------

TEST(SimFtSensorTest, StreamsTwoFramesPerSyncBetweenStartAndStop) {
  const hil::BusMap map = hil::DefaultBusMap();
  const hil::SensorEntry& ua = map.sensors[0];
  CaptureSink sink;
  FtSensorParams mp;  // no noise, no bias
  SimFtSensor sensor(ua, mp, sink);
  const hil::rft::RobotousRft host(ua.rft);
  sensor.Update(0.0, {1.0, -2.5, 49.98, 0.5, -1.25, 4.9995});
  sensor.OnSync();
  EXPECT_TRUE(sink.frames.empty()) << "output is off at power-on";
  EXPECT_TRUE(sensor.HandleFrame(host.StartCommand()));
  sensor.OnSync();
  ASSERT_EQ(sink.frames.size(), 2U);
  EXPECT_EQ(sink.frames[0].id, 0xF1U);
  EXPECT_EQ(sink.frames[1].id, 0xF2U);
  // The golden frames of docs/protocol.md section 9 for this wrench.
  EXPECT_EQ(hil::FormatCanFrame(sink.frames[0]), "0F1#0B0032FF8309C303");
  EXPECT_EQ(hil::FormatCanFrame(sink.frames[1]), "0F2#E8F63C270F000000");
  hil::rft::FtDecodeState ds;
  hil::rft::FtReading reading;
  EXPECT_EQ(host.Decode(sink.frames[0], ds, reading), hil::rft::DecodeStatus::kPending);
  EXPECT_EQ(host.Decode(sink.frames[1], ds, reading), hil::rft::DecodeStatus::kReading);
  EXPECT_NEAR(reading.wrench[2], 49.98, 1e-9);
  EXPECT_TRUE(sensor.HandleFrame(host.StopCommand()));
  sensor.OnSync();
  EXPECT_EQ(sink.frames.size(), 2U);
  EXPECT_TRUE(sensor.HandleFrame(CanFrame::Classic(0xF0, {0x0D, 0, 0, 0, 0, 0, 0, 0})));
  EXPECT_FALSE(sensor.HandleFrame(CanFrame::Classic(0xE6, {0x0B, 0, 0, 0, 0, 0, 0, 0})));
  EXPECT_EQ(sensor.stats().malformed, 1U);
  EXPECT_EQ(sensor.stats().readings_sent, 1U);
}

// ---- sessions on a VirtualBus ---------------------------------------------------------------

SimConfig DefaultConfig() { return LoadSimConfig(SourcePath("config/sim.yaml")); }

/// Records the true joint positions the physics had at each cycle.
class PositionRecorder final : public CycleObserver {
 public:
  explicit PositionRecorder(const SimWorld& world) : world_(world) { q.reserve(4096); }
  void OnCycle(const CycleInfo& info) noexcept override {
    std::array<double, 9> row{};
    for (int j = 0; j < 9; ++j) row[static_cast<std::size_t>(j)] = world_.drive(j).position_rad();
    q.push_back(row);
    times.push_back(info.time_s);
  }
  std::vector<std::array<double, 9>> q;
  std::vector<double> times;

 private:
  const SimWorld& world_;
};

struct RunResult {
  hil::BringupPhase phase = hil::BringupPhase::kWaitBoot;
  std::string failure;
  std::uint64_t cycles = 0;
  std::uint64_t syncs_seen = 0;
  std::uint64_t lines = 0;
  // SYNC count -> ids seen after it (until the next SYNC).
  std::map<std::uint64_t, std::vector<std::uint32_t>> after_sync;
  // Largest |0x6064 of EL2 from TPDO1 after SYNC k - true position at cycle k, in counts|.
  double worst_tpdo_vs_truth_counts = -1.0;
  std::uint64_t truth_rows = 0;
  std::size_t truth_columns = 0;
};

/// A scripted master: brings the nine drives up (canopen::Master + DriveBringup, lock-step),
/// starts the three sensors, commands EL2 a torque, runs `extra_cycles` lock-step cycles, and
/// logs the bus with the SYNC count as the timestamp.
RunResult RunLockStep(std::uint64_t seed, int extra_cycles, const std::string& log_path,
                      const std::string& truth_path = {}) {
  RunResult r;
  hil::VirtualBus vbus("vcan0");
  auto master_ch = vbus.Open();
  auto sniffer = vbus.Open();
  SessionOptions so;
  so.scenario = "elbow_flexion@1.5";
  so.seed = seed;
  so.truth_path = truth_path;
  SimSession session(DefaultConfig(), so, [&](const hil::BusEntry&) { return vbus.Open(); });
  PositionRecorder recorder(session.world());
  if (truth_path.empty()) session.bus().SetObserver(&recorder);

  hil::canopen::ChannelSink sink(*master_ch);
  hil::canopen::MasterOptions mo;
  mo.node_id = 127;
  mo.heartbeat_period_ns = 100'000'000;
  hil::canopen::Master master(sink, mo);
  hil::BringupOptions bo;
  bo.master_node_id = 127;
  bo.master_heartbeat_ms = 100;
  bo.cycle_period_us = 12'500;
  hil::DriveBringup bringup(master, session.bus_map(), "vcan0",
                            std::filesystem::path(SourcePath("config/can")), bo);
  hil::CandumpWriter log(log_path);

  std::int64_t now = 0;
  session.bus().Start(now);
  std::uint64_t sent_cycles = 0;
  int after = -1;  // cycles run after the bring-up; -1 while bringing up
  hil::ReceivedFrame rf;
  const hil::rft::RobotousRft ua(session.bus_map().sensors[0].rft);
  const auto drain_sniffer = [&] {
    while (sniffer->Receive(rf)) {
      const bool sync = rf.frame.id == 0x80 && !rf.frame.extended;
      if (sync) ++r.syncs_seen;
      log.Write(static_cast<std::int64_t>(r.syncs_seen), "vcan0", rf.frame);
      if (!sync) r.after_sync[r.syncs_seen].push_back(rf.frame.id);
    }
  };
  for (int iter = 0; iter < 2'000'000 && after < extra_cycles; ++iter) {
    now += 100'000;  // 100 us of simulated wall time per turn
    session.bus().Service(now);
    while (master_ch->Receive(rf)) master.HandleFrame(rf.frame, now);
    master.Poll(now);
    drain_sniffer();
    if (after < 0) {
      const hil::BringupPhase p = bringup.Step(now);
      if (p == hil::BringupPhase::kFailed) {
        r.phase = p;
        r.failure = bringup.FailureReason();
        return r;
      }
      if (bringup.CycleDue(now, true)) {
        master.SendRpdos();
        master.SendSync(now);
        bringup.CycleSent(now);
        ++sent_cycles;
      }
      if (p == hil::BringupPhase::kDone) {
        r.phase = p;
        after = 0;
        for (const auto& s : session.bus_map().sensors) {
          const hil::rft::RobotousRft prof(s.rft);
          sink.Send(prof.StartCommand());
        }
        bringup.Image(6)->Set<std::int16_t>(0x6071, 0, 150);  // EL2: 150 per mille = 3 N m
      }
      continue;
    }
    // Lock-step: the next cycle as soon as every drive's TPDO1 of the last one arrived.
    bool all = true;
    for (std::uint8_t n = 1; n <= 9; ++n) {
      all = all && master.TpdoStatus(n, 1).received >= sent_cycles;
    }
    if (!all) continue;
    // The mirror now holds TPDO1 of SYNC `sent_cycles`: compare EL2's position with the truth
    // of cycle `sent_cycles` (the state the drives sampled at that SYNC).
    if (truth_path.empty() && sent_cycles >= 1 && sent_cycles <= recorder.q.size()) {
      const double truth = recorder.q[sent_cycles - 1][5];
      const auto counts = bringup.Image(6)->Get<std::int32_t>(0x6064, 0).value_or(0);
      const double cpr = 16384.0 * 100.0 / (2.0 * std::numbers::pi);
      r.worst_tpdo_vs_truth_counts =
          std::max(r.worst_tpdo_vs_truth_counts, std::abs(counts - truth * cpr));
    }
    master.SendRpdos();
    master.SendSync(now);
    ++sent_cycles;
    ++after;
  }
  // Let the last cycle's frames arrive.
  for (int i = 0; i < 10; ++i) {
    now += 100'000;
    session.bus().Service(now);
    while (master_ch->Receive(rf)) master.HandleFrame(rf.frame, now);
    drain_sniffer();
  }
  r.cycles = session.bus().stats().cycles;
  r.lines = log.LinesWritten();
  if (session.truth() != nullptr) {
    session.Flush();
    r.truth_rows = session.truth()->rows();
    r.truth_columns = session.truth()->columns();
  }
  return r;
}

TEST(SimBusLockStepTest, SameConfigAndSeedGiveIdenticalCandumpLogs) {
  const std::string a = TempPath("a.log");
  const std::string b = TempPath("b.log");
  const std::string c = TempPath("c.log");
  const RunResult ra = RunLockStep(7, 200, a);
  ASSERT_EQ(ra.phase, hil::BringupPhase::kDone) << ra.failure;
  const RunResult rb = RunLockStep(7, 200, b);
  const RunResult rc = RunLockStep(8, 200, c);
  const std::string la = ReadFile(a);
  const std::string lb = ReadFile(b);
  ASSERT_GT(ra.lines, 200U * 25U);
  EXPECT_EQ(ra.lines, rb.lines);
  EXPECT_TRUE(la == lb) << "lock-step runs with the same seed differ";
  // The sensor noise seed is on the bus: another seed gives another log (so the comparison
  // above can fail).
  EXPECT_NE(la, ReadFile(c));
  std::printf("[ figures ] lock-step: %llu cycles, %llu candump lines, %zu bytes per run\n",
              static_cast<unsigned long long>(ra.cycles), static_cast<unsigned long long>(ra.lines),
              la.size());
  std::filesystem::remove(a);
  std::filesystem::remove(b);
  std::filesystem::remove(c);
}

TEST(SimBusLockStepTest, EveryDriveAnswersEverySyncAndTheTpdoCarriesTheStateOfThatSync) {
  const std::string log = TempPath("d.log");
  const RunResult r = RunLockStep(1, 120, log);
  ASSERT_EQ(r.phase, hil::BringupPhase::kDone) << r.failure;
  // After the bring-up (last 100 SYNCs): TPDO1 and TPDO2 of all nine drives and both frames
  // of all three sensors follow every SYNC.
  int checked = 0;
  for (std::uint64_t k = r.syncs_seen - 100; k < r.syncs_seen; ++k) {
    const std::vector<std::uint32_t>& ids = r.after_sync.at(k);
    for (std::uint32_t n = 1; n <= 9; ++n) {
      EXPECT_EQ(std::count(ids.begin(), ids.end(), 0x180 + n), 1)
          << "TPDO1 node " << n << " SYNC " << k;
      EXPECT_EQ(std::count(ids.begin(), ids.end(), 0x280 + n), 1) << "TPDO2 node " << n;
    }
    for (const std::uint32_t id : {0xF1U, 0xF2U, 0xE7U, 0xE8U, 0xEDU, 0xEEU}) {
      EXPECT_EQ(std::count(ids.begin(), ids.end(), id), 1) << "sensor id " << id << " SYNC " << k;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 100);
  // The TPDO after SYNC k carries the joint state of cycle k (the state at (k - 1) T), within
  // the encoder's half count of rounding.
  EXPECT_GE(r.worst_tpdo_vs_truth_counts, 0.0);
  EXPECT_LE(r.worst_tpdo_vs_truth_counts, 0.5 + 1e-6);
  std::filesystem::remove(log);
}

TEST(SimBusLockStepTest, GroundTruthHasOneRowPerSync) {
  const std::string log = TempPath("e.log");
  const std::string truth = TempPath("truth.csv");
  const RunResult r = RunLockStep(1, 40, log, truth);
  ASSERT_EQ(r.phase, hil::BringupPhase::kDone) << r.failure;
  EXPECT_EQ(r.truth_rows, r.cycles);
  std::ifstream in(truth);
  std::string line;
  std::vector<std::string> rows;
  std::string header;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header.empty()) {
      header = line;
      continue;
    }
    rows.push_back(line);
  }
  ASSERT_EQ(rows.size(), r.cycles);
  const auto fields = [](const std::string& s) { return std::count(s.begin(), s.end(), ',') + 1; };
  EXPECT_EQ(static_cast<std::size_t>(fields(header)), r.truth_columns);
  EXPECT_THAT(header, HasSubstr("exo_q_EL2"));
  EXPECT_THAT(header, HasSubstr("strap_UA_fx"));
  EXPECT_THAT(header, HasSubstr("ref_q_elbow_flexion"));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    ASSERT_EQ(static_cast<std::size_t>(fields(rows[i])), r.truth_columns) << "row " << i;
    ASSERT_EQ(rows[i].substr(0, rows[i].find(',')), std::to_string(i + 1));
  }
  std::filesystem::remove(log);
  std::filesystem::remove(truth);
}

// ---- several buses --------------------------------------------------------------------------

TEST(SimBusBarrierTest, PhysicsStepsWhenSyncKHasArrivedOnEveryBus) {
  const std::string eds = SourcePath("config/devices/cst_drive.eds");
  std::string map =
      "buses:\n  - {name: vcan0, bitrate: 1000000}\n  - {name: vcan1, bitrate: 1000000}\n";
  map +=
      "pdos:\n  rpdo1: {transmission: 1, map: [0x60400010, 0x60710010]}\n"
      "  tpdo1: {transmission: 1, map: [0x60410010, 0x60640020, 0x60770010]}\n"
      "  tpdo2: {transmission: 1, map: [0x606C0020]}\ndrives:\n";
  const char* joints[] = {"SC1", "SC2", "SH1", "SH2", "EL1", "EL2", "WR1", "WR2", "WR3"};
  for (int n = 1; n <= 9; ++n) {
    map += "  - {joint: " + std::string(joints[n - 1]) + ", node: " + std::to_string(n) +
           ", bus: " + (n <= 5 ? "vcan0" : "vcan1") + ", eds: " + eds +
           ", counts_per_rev: 16384, gear_ratio: 100, rated_torque_mnm: 300}\n";
  }
  map +=
      "sensors:\n  - {name: UA, profile: robotous-rft, bus: vcan1, ids: [0xF0, 0xF1, 0xF2], "
      "force_range_n: 50, torque_range_nm: 5}\n";
  const std::string map_path = TempPath("two_buses.yaml");
  std::ofstream(map_path) << map;
  SimConfig config = DefaultConfig();
  config.bus_map = map_path;
  hil::VirtualBus bus0("vcan0");
  hil::VirtualBus bus1("vcan1");
  auto m0 = bus0.Open();
  auto m1 = bus1.Open();
  SessionOptions so;
  so.scenario = "elbow_flexion@1.5";
  SimSession session(config, so, [&](const hil::BusEntry& b) {
    return b.name == "vcan0" ? bus0.Open() : bus1.Open();
  });
  SimBus& sb = session.bus();
  sb.Start(0);
  const CanFrame sync = CanFrame::Classic(0x80, {});
  const double T = 0.0125;
  m0->Send(sync);
  sb.Service(1000);
  EXPECT_EQ(sb.stats().cycles, 0U) << "bus vcan1 has not had SYNC 1 yet";
  m0->Send(sync);  // SYNC 2 on vcan0 before SYNC 1 on vcan1: must wait
  sb.Service(2000);
  EXPECT_TRUE(sb.Held(0));
  EXPECT_EQ(sb.syncs(0), 1U);
  EXPECT_DOUBLE_EQ(session.world().time_s(), 0.0);
  m1->Send(sync);
  sb.Service(3000);
  EXPECT_EQ(sb.stats().cycles, 1U);
  EXPECT_FALSE(sb.Held(0));
  EXPECT_EQ(sb.syncs(0), 2U);  // the held SYNC was acted on after the step
  EXPECT_EQ(sb.syncs(1), 1U);
  EXPECT_NEAR(session.world().time_s(), T, 1e-12);
  m1->Send(sync);
  sb.Service(4000);
  EXPECT_EQ(sb.stats().cycles, 2U);
  EXPECT_NEAR(session.world().time_s(), 2 * T, 1e-12);
  EXPECT_EQ(sb.stats().held_syncs, 1U);
  EXPECT_EQ(sb.sub_steps_per_cycle(), 13);  // 12.5 ms / ceil(12.5) = 0.9615 ms sub-steps
  std::filesystem::remove(map_path);
}

// ---- configuration errors -------------------------------------------------------------------

/// The message ParseSimConfig() throws for `text` read as `name`, or "no error".
std::string ParseError(const std::string& text, const std::string& name) {
  try {
    ParseSimConfig(text, name, ".");
  } catch (const SimConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(SimConfigTest, DefaultFileLoadsAndBadValuesNameFileLineAndKey) {
  const SimConfig c = DefaultConfig();
  EXPECT_EQ(c.cycle_period_ns, 12'500'000);
  EXPECT_NEAR(c.SubStep(), 0.0125 / 13, 1e-15);
  const auto error = [](const std::string& text) { return ParseError(text, "test.yaml"); };
  EXPECT_EQ(error("physics:\n  friction: maybe\n"),
            "test.yaml:2: physics.friction: expected true or false, got 'maybe'");
  EXPECT_THAT(error("cycle_period_us: 50\n"), HasSubstr("test.yaml:1: cycle_period_us: expected"));
  EXPECT_THAT(error("sensors:\n  noise_std: [1, 2]\n"),
              HasSubstr("test.yaml:2: sensors.noise_std: expected a list of 6 numbers"));
  EXPECT_THAT(error("human:\n  hold: 1\n"),
              HasSubstr("test.yaml:2: human.hold: unknown key (expected one of: enabled"));
  EXPECT_THAT(error("paths: [a]\n"), HasSubstr("test.yaml:1: paths: expected a mapping"));
  EXPECT_THROW(LoadSimConfig("/nonexistent/sim.yaml"), SimConfigError);
}

// drives.holding_brake and human.joint_impedance_scale (docs/simulator.md "Configuration"): read,
// range-checked with the file, line and key, and the scale reaches the person's joint gains.
TEST(SimConfigTest, HoldingBrakeAndJointImpedanceScaleParseAndReachTheSession) {
  const SimConfig d = DefaultConfig();
  EXPECT_TRUE(d.holding_brakes);
  EXPECT_EQ(d.joint_impedance_scale, 1.0);
  const SimConfig c = ParseSimConfig(
      "drives:\n  holding_brake: false\nhuman:\n  joint_impedance_scale: 3\n", "t.yaml", ".");
  EXPECT_FALSE(c.holding_brakes);
  EXPECT_EQ(c.joint_impedance_scale, 3.0);
  const auto error = [](const std::string& text) { return ParseError(text, "t.yaml"); };
  EXPECT_THAT(error("human:\n  joint_impedance_scale: 6\n"),
              AllOf(HasSubstr("t.yaml:2: human.joint_impedance_scale"), HasSubstr("5")));
  EXPECT_THAT(error("drives:\n  holding_brake: 1.5\n"),
              HasSubstr("t.yaml:2: drives.holding_brake: expected true or false"));

  hil::VirtualBus vbus("vcan0");
  SessionOptions so;
  so.scenario = "elbow_flexion@1.5";
  SimConfig stiff = DefaultConfig();
  stiff.joint_impedance_scale = 3.0;
  SimSession base(DefaultConfig(), so, [&](const hil::BusEntry&) { return vbus.Open(); });
  SimSession three(stiff, so, [&](const hil::BusEntry&) { return vbus.Open(); });
  const human::MotorParameters& p0 = base.human()->motor().parameters();
  const human::MotorParameters& p3 = three.human()->motor().parameters();
  EXPECT_TRUE(p3.stiffness.isApprox(3.0 * p0.stiffness));
  EXPECT_TRUE(p3.damping.isApprox(3.0 * p0.damping));
  EXPECT_TRUE(p3.hand_stiffness.isApprox(p0.hand_stiffness)) << "the hand's own is not scaled";
}

std::string SessionError(const SimConfig& config, const std::string& scenario) {
  hil::VirtualBus vbus("vcan0");
  SessionOptions so;
  so.scenario = scenario;
  try {
    SimSession s(config, so, [&](const hil::BusEntry&) { return vbus.Open(); });
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

TEST(SimSessionTest, BadScenarioNameOrFileIsAnErrorNamingIt) {
  EXPECT_THAT(SessionError(DefaultConfig(), "elbow_flexion@9"),
              HasSubstr("no scenario 'elbow_flexion@9' (scenarios: arm_lift@0.5"));
  // A scenario file with a bad value: the error names the file, the line and the key.
  const std::filesystem::path dir = TempPath("scenarios");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "bad.yaml") << "name: bad\ntask: elbow_flexion\ncycles: 2\npeak_speed: 4\n";
  SimConfig config = DefaultConfig();
  config.scenarios = dir;
  EXPECT_THAT(SessionError(config, "bad@4"), HasSubstr("bad.yaml:4: peak_speed:"));
  std::filesystem::remove_all(dir);
  // A bus map whose drive names a joint the exoskeleton does not have.
  const std::string map_path = TempPath("bad_joint.yaml");
  std::string text = ReadFile(SourcePath("config/can/bus_map.yaml"));
  text.replace(text.find("joint: WR3"), 10, "joint: WR4");
  const std::string eds_rel = "../devices/cst_drive.eds";
  for (std::size_t at = text.find(eds_rel); at != std::string::npos; at = text.find(eds_rel)) {
    text.replace(at, eds_rel.size(), SourcePath("config/devices/cst_drive.eds"));
  }
  std::ofstream(map_path) << text;
  config = DefaultConfig();
  config.bus_map = map_path;
  EXPECT_THAT(SessionError(config, "elbow_flexion@1.5"),
              HasSubstr("drive WR4 (node 9): the exoskeleton has no joint 'WR4'"));
  std::filesystem::remove(map_path);
}

}  // namespace
}  // namespace exo::sim::devices

namespace exo::sim::devices {
namespace {

// The person performs the whole scenario strapped into the unpowered exoskeleton (drives not
// started: no torque, friction on), paced by bare SYNCs in lock-step. Measured, not assumed:
// the scene stays finite, and the arm's tracking error and strap forces stay bounded.
TEST(SimSessionTest, PersonDragsTheUnpoweredExoskeletonThroughTheTask) {
  hil::VirtualBus vbus("vcan0");
  auto master = vbus.Open();
  SessionOptions so;
  so.scenario = "elbow_flexion@1.5";
  // Strapped in from t = 0: with no drive holding it, the unpowered exoskeleton would fall
  // through the donning phase (straps.attach_s, docs/simulator.md "Donning") and be caught by
  // the straps as they engage; this test is the person dragging it, strapped in.
  SimConfig config = DefaultConfig();
  config.strap_engagement = StrapEngagement{};
  config.holding_brakes = false;  // an exoskeleton without brakes: its joints coast unpowered
  SimSession session(config, so, [&](const hil::BusEntry&) { return vbus.Open(); });
  SimBus& bus = session.bus();
  HumanArmDriver& human = *session.human();
  bus.Start(0);
  const double end_s = human.task().duration() + 1.5;  // hold + lead-in + task
  double worst_err = 0.0;
  double worst_force = 0.0;
  double worst_exo_speed = 0.0;
  human::TaskSample ref;
  std::int64_t now = 0;
  while (session.world().time_s() < end_s) {
    now += 12'500'000;
    master->Send(CanFrame::Classic(0x80, {}));
    bus.Service(now);
    human::Vector9 q;
    human::Vector9 qd;
    human.ReadArm(session.world(), q, qd);
    human.ReferenceAt(session.world().time_s(), ref);
    ASSERT_TRUE(q.allFinite()) << "at " << session.world().time_s() << " s";
    worst_err = std::max(worst_err, (ref.q - q).cwiseAbs().maxCoeff());
    for (int s = 0; s < session.world().num_straps(); ++s) {
      worst_force = std::max(worst_force, session.world().strap(s).state().force.length());
    }
    for (int j = 0; j < 9; ++j) {
      worst_exo_speed =
          std::max(worst_exo_speed, std::abs(session.world().drive(j).velocity_rad_s()));
    }
  }
  std::printf(
      "[ figures ] %s with the unpowered exoskeleton: %.2f s, worst joint error %.3f rad, "
      "worst strap force %.1f N, worst exo joint speed %.2f rad/s, effort %.1f N^2 m^2 s\n",
      so.scenario.c_str(), session.world().time_s(), worst_err, worst_force, worst_exo_speed,
      human.effort().squared_torque);
  // Bounds: the unpowered exoskeleton's weight is resistance the person's internal model does
  // not know, taken up by the joint stiffness: EL2's gravity torque reaches 3.9 N m
  // (docs/models.md) against Kp 15 N m/rad at the elbow, i.e. about 0.26 rad (measured 0.27);
  // strap forces of tens of N (measured 45 N = 10 mm at 4.5 N/mm). 1.5x what was measured, so
  // a regression that lets the straps or the exoskeleton run away fails.
  EXPECT_LT(worst_err, 0.41);
  EXPECT_LT(worst_force, 70.0);
  EXPECT_LT(worst_exo_speed, 3.5);
}

// Bare SYNCs, no controller: the drives stay in Switch on disabled. With the holding brakes
// (the default) the exoskeleton stays where it was donned until the straps have closed
// (straps.attach_s 0.45 s + engage_s 0.1 s); without them it falls through the donning phase,
// the misalignment the straps were seated on before (docs/simulator.md "Holding brake").
TEST(SimSessionTest, HoldingBrakesKeepTheExoskeletonWhereItWasDonned) {
  const auto run = [](bool brakes) {
    hil::VirtualBus vbus("vcan0");
    auto master = vbus.Open();
    SessionOptions so;
    so.scenario = "elbow_flexion@1.5";
    SimConfig config = DefaultConfig();
    config.holding_brakes = brakes;
    SimSession session(config, so, [&](const hil::BusEntry&) { return vbus.Open(); });
    std::array<double, 9> q0{};
    for (int j = 0; j < 9; ++j)
      q0[static_cast<std::size_t>(j)] = session.world().drive(j).position_rad();
    session.bus().Start(0);
    std::int64_t now = 0;
    double worst = 0.0;
    while (session.world().time_s() < 0.6) {
      now += 12'500'000;
      master->Send(CanFrame::Classic(0x80, {}));
      session.bus().Service(now);
      for (int j = 0; j < 9; ++j) {
        worst = std::max(worst, std::abs(session.world().drive(j).position_rad() -
                                         q0[static_cast<std::size_t>(j)]));
      }
    }
    return worst;
  };
  const double braked = run(true);
  const double unbraked = run(false);
  std::printf(
      "[ figures ] worst exo joint excursion to 0.6 s: braked %.2e rad, unbraked %.3f rad\n",
      braked, unbraked);
  // Braked: creep at the solver's tolerance, below an encoder count (3.8e-6 rad) per joint even
  // with the straps engaging on the person's donning pose; unbraked: the fall of the issue-17
  // diagnosis, about 0.08 rad at SC1 in 50 ms, more by 0.6 s.
  EXPECT_LT(braked, 1e-4);
  EXPECT_GT(unbraked, 0.05);
}

}  // namespace
}  // namespace exo::sim::devices
