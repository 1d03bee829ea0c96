// Writes CAN frames encoded by exohil's own encoders (PDO codec with the default bus map, RFT
// profile, canopen EMCY/NMT/heartbeat builders) together with the physical values they were
// made from, one frame per line:
//
//   <candump frame text> <signal>=<value> ...      e.g. 183#37123930000083FF Statusword=4663 ...
//
// check_dbc.py decodes each frame with canmatrix from config/can/exohil.dbc and compares.
// A key "A+B" means the sum of signal A (from the previous line's frame or this one) and B.
// "--corrupt" shifts one expected value so the checker's failure path is tested too.
#include <cstring>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "exo/hil/bus_map.hpp"
#include "exo/hil/candump_log.hpp"
#include "exo/hil/canopen/emcy.hpp"
#include "exo/hil/canopen/nmt.hpp"
#include "exo/hil/cia402/drive.hpp"
#include "exo/hil/cia402/pdo_codec.hpp"
#include "exo/hil/rft/robotous_rft.hpp"

namespace {

using exo::hil::CanFrame;

struct Vector {
  CanFrame frame;
  std::vector<std::pair<std::string, double>> expect;
};

void Emit(std::ostream& out, const Vector& v) {
  out << exo::hil::FormatCanFrame(v.frame);
  for (const auto& [k, x] : v.expect) {
    std::ostringstream num;
    num.precision(17);
    num << x;
    out << ' ' << k << '=' << num.str();
  }
  out << '\n';
}

CanFrame Sdo(std::uint32_t id, std::uint8_t cs, std::uint16_t index, std::uint8_t sub,
             std::uint32_t data) {
  CanFrame f = CanFrame::Classic(id, {cs, 0, 0, sub, 0, 0, 0, 0});
  exo::hil::PutLe<std::uint16_t>(f.data, 1, index);
  exo::hil::PutLe<std::uint32_t>(f.data, 4, data);
  return f;
}

// Collects what a drive sends.
class Capture final : public exo::hil::canopen::FrameSink {
 public:
  exo::hil::SendStatus Send(const CanFrame& f) noexcept override {
    frames.push_back(f);
    return exo::hil::SendStatus::kOk;
  }
  std::vector<CanFrame> frames;
};

// A motor reporting fixed values.
class FixedPlant final : public exo::hil::cia402::DrivePlant {
 public:
  explicit FixedPlant(exo::hil::cia402::PlantState s) : state_(s) {}
  void OnSync(const exo::hil::cia402::PlantCommand&,
              exo::hil::cia402::PlantState& s) noexcept override {
    s = state_;
  }

 private:
  exo::hil::cia402::PlantState state_;
};

// Frames of a real emulated drive (the EDS, SlaveNode and PDO engine in the loop): TPDO1 and
// TPDO2 in Operation enabled, then the EMCY of an injected fault.
void AddDriveFrames(std::vector<Vector>& out, const std::string& eds) {
  using namespace exo::hil;
  Capture sink;
  cia402::Cia402Drive drive(eds, 4, sink);
  FixedPlant plant({-7654321, 123456, -321});
  drive.SetPlant(&plant);
  std::int64_t now = 1'000'000'000;
  drive.Start(now);
  drive.HandleFrame(canopen::NmtFrame(canopen::NmtCommand::kStart, 4), now);
  const auto write = [&](std::uint16_t index, auto v) {
    const auto b = canopen::EncodeValue(v);
    drive.od().Write(index, 0, b, canopen::Origin::kSdo);
  };
  write(0x6060, std::int8_t{10});
  for (const int cw : {0x06, 0x07, 0x0F}) write(0x6040, static_cast<std::uint16_t>(cw));
  sink.frames.clear();
  drive.HandleFrame(CanFrame::Classic(0x080, {}), now);
  for (const CanFrame& f : sink.frames) {
    if (f.id == 0x184) {
      out.push_back(
          {f, {{"Statusword", 0x1337}, {"PositionActual", -7654321}, {"TorqueActual", -321}}});
    } else if (f.id == 0x284) {
      out.push_back({f, {{"VelocityActual", 123456}}});
    }
  }
  sink.frames.clear();
  drive.Fault(0x3210);  // DC link over-voltage: register generic + voltage
  drive.Poll(now);
  for (const CanFrame& f : sink.frames) {
    if (f.id == 0x084) {
      out.push_back(
          {f, {{"ErrorCode", 0x3210}, {"ErrorRegister", 0x05}, {"ManufacturerError", 0}}});
    }
  }
}

std::vector<Vector> Build() {
  using namespace exo::hil;
  using cia402::PackPdo;
  std::vector<Vector> out;
  const BusMap map = DefaultBusMap();

  out.push_back(
      {canopen::NmtFrame(canopen::NmtCommand::kStart, 0), {{"NMT_Command", 1}, {"NMT_Node", 0}}});
  out.push_back({canopen::NmtFrame(canopen::NmtCommand::kResetNode, 7),
                 {{"NMT_Command", 0x81}, {"NMT_Node", 7}}});
  out.push_back({CanFrame::Classic(0x080, {0x2A}), {{"SYNC_Counter", 42}}});

  for (const DriveEntry& d : map.drives) {
    const int n = d.node;
    // TPDO1: statusword, position [counts], torque [per mille]; values vary per node and sign.
    const std::int64_t sw = n % 2 == 0 ? 0x1237 : 0x0250;
    const std::int64_t pos = (n - 5) * 1234567;
    const std::int64_t tq = (n % 3 == 0 ? -1 : 1) * n * 111;
    CanFrame f;
    const std::int64_t t1[] = {sw, pos, tq};
    PackPdo(d.pdos.tpdo[0]->mapping, t1, 0x180U + d.node, f);
    out.push_back({f,
                   {{"Statusword", double(sw)},
                    {"PositionActual", double(pos)},
                    {"TorqueActual", double(tq)}}});
    const std::int64_t vel = (5 - n) * 98765;
    const std::int64_t t2[] = {vel};
    PackPdo(d.pdos.tpdo[1]->mapping, t2, 0x280U + d.node, f);
    out.push_back({f, {{"VelocityActual", double(vel)}}});
    const std::int64_t cw = n % 2 == 0 ? 0x000F : 0x0080;
    const std::int64_t target = (n % 2 == 0 ? -1 : 1) * (1000 - n * 50);
    const std::int64_t r1[] = {cw, target};
    PackPdo(d.pdos.rpdo[0]->mapping, r1, 0x200U + d.node, f);
    out.push_back({f, {{"Controlword", double(cw)}, {"TargetTorque", double(target)}}});

    canopen::EmcyMessage e;
    e.code = 0x2310;  // over-current: the drive fault of the golden EMCY
    e.error_register = 0x03;
    e.manufacturer = {0x01, 0x02, 0x03, 0x04, static_cast<std::uint8_t>(n)};
    // ManufacturerError is bytes 3..7 little-endian: 01 02 03 04 n -> n << 32 | 0x04030201.
    out.push_back({canopen::EmcyFrame(0x080U + d.node, e),
                   {{"ErrorCode", 0x2310},
                    {"ErrorRegister", 3},
                    {"ManufacturerError", double((std::uint64_t(n) << 32) | 0x04030201ULL)}}});
    out.push_back(
        {canopen::HeartbeatFrame(d.node, canopen::NmtState::kOperational), {{"NMT_State", 5}}});
    out.push_back(
        {canopen::HeartbeatFrame(d.node, canopen::NmtState::kInitialising), {{"NMT_State", 0}}});
    // SDO: download 0x6060 = 10 (canopen-facts.md example for node 3), its answer, an abort.
    out.push_back(
        {Sdo(0x600U + d.node, 0x2F, 0x6060, 0, 10),
         {{"SDO_Command", 0x2F}, {"SDO_Index", 0x6060}, {"SDO_SubIndex", 0}, {"SDO_Data", 10}}});
    out.push_back(
        {Sdo(0x580U + d.node, 0x60, 0x6060, 0, 0),
         {{"SDO_Command", 0x60}, {"SDO_Index", 0x6060}, {"SDO_SubIndex", 0}, {"SDO_Data", 0}}});
    out.push_back({Sdo(0x580U + d.node, 0x80, 0x6060, 0, 0x06090030U),
                   {{"SDO_Command", 0x80},
                    {"SDO_Index", 0x6060},
                    {"SDO_SubIndex", 0},
                    {"SDO_Data", double(0x06090030U)}}});
  }

  const rft::Wrench kWrenches[] = {
      {1.0, -2.5, 49.98, 0.5, -1.25, 4.9995},
      {-12.34, 0.02, -49.0, -0.0005, 3.3335, -4.2},
      {60.0, 0.0, -0.04, -7.0, 0.1275, 0.128},  // Fx and Tx beyond the 50 N / 5 N m range
  };
  for (const SensorEntry& s : map.sensors) {
    const rft::RobotousRft p(s.rft);
    out.push_back({p.StartCommand(), {{"RFT_Command", 0x0B}, {"RFT_Reserved", 0}}});
    out.push_back({p.StopCommand(), {{"RFT_Command", 0x0C}, {"RFT_Reserved", 0}}});
    out.push_back({p.IdentityCommand(), {{"RFT_Command", 0x02}, {"RFT_Reserved", 0}}});
    {
      // The identity answer's first frame: bytes 1..7 of the serial, big-endian in Serial_1_7.
      std::array<CanFrame, 2> fr;
      p.EncodeIdentity(s.serial, fr);
      double chars = 0;
      for (std::size_t i = 1; i < 8; ++i) chars = chars * 256 + fr[0].data[i];
      out.push_back({fr[0], {{"RFT_Answer", 0x02}, {"Serial_1_7", chars}}});
    }
    for (const rft::Wrench& w : kWrenches) {
      std::array<CanFrame, 2> fr;
      const rft::EncodeResult r = p.EncodeReading(w, fr);
      rft::Wrench c = w;  // expected values: the sensor clips to its range
      for (std::size_t i = 0; i < 6; ++i) {
        const double lim = i < 3 ? s.rft.force_range_n : s.rft.torque_range_nm;
        c[i] = std::max(-lim, std::min(lim, c[i]));
      }
      out.push_back({fr[0], {{"RFT_Answer", 0x0B}, {"Fx", c[0]}, {"Fy", c[1]}, {"Fz", c[2]}}});
      Vector v2{fr[1], {{"Tx_hi+Tx_lo", c[3]}, {"Ty", c[4]}, {"Tz", c[5]}}};
      const char* kAxis[] = {"Fx", "Fy", "Fz", "Tx", "Ty", "Tz"};
      for (std::size_t i = 0; i < 6; ++i) {
        v2.expect.emplace_back(std::string("Overload_") + kAxis[i], (r.overload_mask >> i) & 1U);
      }
      v2.expect.emplace_back("OverloadFlags", r.overload_mask);
      v2.expect.emplace_back("WireSaturationFlags", 0);
      v2.expect.emplace_back("RFT_Status2", 0);
      out.push_back(v2);
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  bool corrupt = false;
  std::string eds;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--corrupt") == 0) {
      corrupt = true;
    } else if (std::strcmp(argv[i], "--eds") == 0 && i + 1 < argc) {
      eds = argv[++i];
    } else {
      std::cerr << "usage: exo_dbc_vectors --eds CST_DRIVE_EDS [--corrupt]\n";
      return 2;
    }
  }
  if (eds.empty()) {
    std::cerr << "usage: exo_dbc_vectors --eds CST_DRIVE_EDS [--corrupt]\n";
    return 2;
  }
  std::vector<Vector> v = Build();
  const std::size_t before = v.size();
  try {
    AddDriveFrames(v, eds);
  } catch (const std::exception& e) {
    std::cerr << "exo_dbc_vectors: " << e.what() << '\n';
    return 2;
  }
  if (v.size() != before + 3) {
    std::cerr << "exo_dbc_vectors: the emulated drive sent " << v.size() - before
              << " of the 3 expected frames (TPDO1, TPDO2, EMCY)\n";
    return 2;
  }
  if (corrupt) {
    // One TPDO1 torque off by 2 per mille (the DBC resolution is 1): the check must fail.
    for (Vector& x : v) {
      if (x.frame.id == 0x185) x.expect[2].second += 2;
    }
  }
  for (const Vector& x : v) Emit(std::cout, x);
  return 0;
}
