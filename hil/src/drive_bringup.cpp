#include "exo/hil/drive_bringup.hpp"

#include <algorithm>
#include <array>
#include <optional>
#include <stdexcept>
#include <utility>

#include "exo/hil/canopen/cob_id.hpp"
#include "exo/hil/canopen/eds.hpp"
#include "exo/hil/canopen/objects.hpp"
#include "exo/hil/canopen/pdo.hpp"
#include "exo/hil/cia402/objects.hpp"
#include "exo/hil/cia402/state_machine.hpp"
#include "exo/hil/hex_text.hpp"

namespace exo::hil {
namespace {

using canopen::NmtState;
using canopen::SdoAbortCode;
using canopen::SdoClientState;

constexpr std::uint32_t kCia402Profile = 0x0192;

std::string Ms(std::int64_t ns) { return std::to_string(ns / 1'000'000) + " ms"; }

/// One SDO upload of the identification step.
struct Upload {
  std::uint16_t index;
  std::uint8_t sub;
  bool optional;  // an abort is tolerated (the object is not mandatory)
};
constexpr std::array<Upload, 6> kIdentify = {
    {{canopen::idx::kDeviceType, 0, false},
     {canopen::idx::kIdentity, canopen::identity_sub::kVendorId, false},
     {canopen::idx::kIdentity, canopen::identity_sub::kProductCode, false},
     {canopen::idx::kIdentity, canopen::identity_sub::kRevision, true},
     {canopen::idx::kDeviceName, 0, true},
     {cia402::idx::kRatedTorque, 0, false}}};

/// 0x60C2: mantissa (u8) and power-of-ten exponent of the cycle period, e.g. 12 500 us ->
/// 125 x 10^-4 s, 1 000 us -> 1 x 10^-3 s. A period whose mantissa needs more than 8 bits and has
/// no trailing zero is rounded to the nearest coarser unit (333 us -> 33 x 10^-5 s).
std::pair<std::uint8_t, std::int8_t> InterpolationPeriod(std::uint32_t us) {
  std::uint32_t value = us;
  std::int8_t exponent = -6;
  while (value > 255U || (value % 10U == 0U && value != 0U && exponent < 0)) {
    if (value % 10U != 0U && value > 255U) {
      // Cannot be represented exactly with a u8 mantissa: round to the nearest coarser unit.
      value = (value + 5U) / 10U;
    } else {
      value /= 10U;
    }
    ++exponent;
  }
  return {static_cast<std::uint8_t>(value), exponent};
}

/// The bus map's PDOs of drive `d` must compile against its EDS (else the remap would be refused
/// by the drive halfway through the bring-up), and the walk needs the statusword in TPDO1 and
/// the controlword in an RPDO. Throws std::invalid_argument naming the node, the PDO and the EDS.
void CheckPdoLayouts(const DriveEntry& d, const canopen::ObjectDictionary& image,
                     const std::filesystem::path& eds) {
  const std::string who = "bring-up: node " + std::to_string(d.node) + " (" + d.joint + "): ";
  bool controlword = false;
  for (unsigned i = 0; i < 4; ++i) {
    for (const bool rx : {true, false}) {
      const auto& layout = rx ? d.pdos.rpdo[i] : d.pdos.tpdo[i];
      if (!layout) continue;
      canopen::PdoMap map;
      const canopen::SdoAbortCode code = canopen::CompilePdoMap(
          image, layout->mapping, rx ? canopen::PdoDirection::kRpdo : canopen::PdoDirection::kTpdo,
          map);
      if (code != canopen::SdoAbortCode::kNone) {
        std::string msg = who;
        msg += rx ? "rpdo" : "tpdo";
        msg += std::to_string(i + 1);
        msg += " mapping";
        for (const std::uint32_t w : layout->mapping) {
          msg += ' ';
          msg += HexText(w, 8);
        }
        msg += " cannot be mapped with ";
        msg += eds.string();
        msg += ": ";
        msg += canopen::ToString(code);
        msg += " (";
        msg += HexText(static_cast<std::uint32_t>(code), 8);
        msg += ')';
        throw std::invalid_argument(msg);
      }
      for (const std::uint32_t w : layout->mapping) {
        controlword =
            controlword || (rx && w == canopen::MappingWord(cia402::idx::kControlword, 0, 16));
      }
    }
  }
  const auto& tpdo1 = d.pdos.tpdo[0];
  const bool statusword = tpdo1 && std::find(tpdo1->mapping.begin(), tpdo1->mapping.end(),
                                             canopen::MappingWord(cia402::idx::kStatusword, 0,
                                                                  16)) != tpdo1->mapping.end();
  if (!statusword || !controlword) {
    throw std::invalid_argument(
        who +
        "the bus map must map the statusword 0x6041 in tpdo1 and the controlword 0x6040 in "
        "an rpdo: the CiA 402 walk to Operation enabled runs on them");
  }
}

}  // namespace

std::string_view ToString(BringupPhase p) noexcept {
  switch (p) {
    case BringupPhase::kWaitBoot: return "waiting for boot-up";
    case BringupPhase::kConfiguring: return "configuring";
    case BringupPhase::kStarting: return "starting";
    case BringupPhase::kEnabling: return "enabling";
    case BringupPhase::kDone: return "done";
    case BringupPhase::kFailed: return "failed";
  }
  return "unknown";
}

struct DriveBringup::NodeRun {
  enum class Step : std::uint8_t { kBoot, kIdentify, kConfigure, kVerify, kVerifyStatus, kReady };
  std::uint8_t node = 0;
  DriveEntry entry;
  std::unique_ptr<canopen::ObjectDictionary> image;
  std::size_t identity_index = 0;  // index into identities_
  Step step = Step::kBoot;
  std::size_t upload = 0;       // next kIdentify entry
  bool upload_started = false;  // an upload is in flight
  std::uint16_t last_cw = 0;
  std::uint64_t boots_at_start = 0;  // boot-ups seen before our reset communication
  std::uint64_t tpdo1_at_cycle = 0;  // TPDO1 count when the last cycle was sent
};

DriveBringup::DriveBringup(canopen::Master& master, const BusMap& map, std::string_view bus,
                           const std::filesystem::path& eds_dir, const BringupOptions& options)
    : master_(master), options_(options) {
  if (options.cycle_period_us == 0 || options.cycle_period_us > 255'000) {
    throw std::invalid_argument("bring-up: cycle_period_us must be 1..255000, got " +
                                std::to_string(options.cycle_period_us));
  }
  if (options.master_node_id != 0 && options.master_heartbeat_ms != 0 &&
      options.heartbeat_timeout_ms == 0 && 3U * options.master_heartbeat_ms > 0xFFFFU) {
    // 0x1016:n holds the consumer time in 16 bits: masking 3 x 30000 ms would give 24464 ms.
    throw std::invalid_argument(
        "bring-up: the drives would watch the master's heartbeat for 3 x master_heartbeat_ms = " +
        std::to_string(3U * options.master_heartbeat_ms) +
        " ms, more than 0x1016 holds (65535 ms); set heartbeat_timeout_ms");
  }
  // Everything that can fail comes before the first AddNode(): the master keeps pointers to the
  // images, so a half-built bring-up must not leave nodes behind in it.
  for (const DriveEntry& d : map.drives) {
    if (d.bus != bus) continue;
    if (master_.Node(d.node).added) {
      throw std::invalid_argument("bring-up: node " + std::to_string(d.node) + " (" + d.joint +
                                  ") is already added to the master");
    }
    if (d.node == options.master_node_id) {
      throw std::invalid_argument("bring-up: node " + std::to_string(d.node) + " (" + d.joint +
                                  ") has the master's own node id");
    }
    auto run = std::make_unique<NodeRun>();
    run->node = d.node;
    run->entry = d;
    const std::filesystem::path eds = eds_dir / d.eds;
    run->image = std::make_unique<canopen::ObjectDictionary>(canopen::LoadEds(eds, d.node));
    CheckPdoLayouts(d, *run->image, eds);
    run->identity_index = identities_.size();
    DriveIdentity id;
    id.node = d.node;
    id.joint = d.joint;
    identities_.push_back(std::move(id));
    nodes_.push_back(std::move(run));
  }
  if (nodes_.empty()) {
    throw std::invalid_argument("bring-up: the bus map has no drive on bus '" + std::string(bus) +
                                "'");
  }
  const std::int64_t timeout_ms = options.heartbeat_timeout_ms != 0
                                      ? options.heartbeat_timeout_ms
                                      : 3LL * options.drive_heartbeat_ms;
  for (const auto& run : nodes_) {
    canopen::MasterNodeConfig cfg;
    cfg.heartbeat_timeout_ns = timeout_ms * 1'000'000;
    cfg.image = run->image.get();
    master_.AddNode(run->node, cfg);
  }
}

DriveBringup::~DriveBringup() = default;

canopen::ObjectDictionary* DriveBringup::Image(std::uint8_t node) noexcept {
  for (auto& n : nodes_) {
    if (n->node == node) return n->image.get();
  }
  return nullptr;
}

void DriveBringup::Fail(std::uint8_t node, std::string reason) {
  if (phase_ == BringupPhase::kFailed) return;
  phase_ = BringupPhase::kFailed;
  failed_node_ = node;
  if (node != 0) {
    for (const auto& n : nodes_) {
      if (n->node == node) {
        std::string prefix = "node " + std::to_string(node) + " (" + n->entry.joint + "): ";
        reason.insert(0, prefix);
      }
    }
  }
  failure_ = std::move(reason);
  CommandSafeState();
}

void DriveBringup::CommandSafeState() noexcept {
  for (auto& n : nodes_) {
    n->image->Set<std::uint16_t>(cia402::idx::kControlword, 0, 0x0000);
    n->image->Set<std::int16_t>(cia402::idx::kTargetTorque, 0, 0);
    n->last_cw = 0;
  }
}

void DriveBringup::StepIdentify(NodeRun& n, std::int64_t now_ns) {
  canopen::SdoClient* sdo = master_.Sdo(n.node);
  DriveIdentity& id = identities_[n.identity_index];
  while (n.upload < kIdentify.size()) {
    const Upload& u = kIdentify[n.upload];
    if (!n.upload_started) {
      if (!sdo->StartUpload(u.index, u.sub, now_ns)) return;  // client busy: next step
      n.upload_started = true;
      return;
    }
    if (sdo->State() == SdoClientState::kBusy) return;
    n.upload_started = false;
    if (sdo->State() == SdoClientState::kAborted) {
      const SdoAbortCode code = sdo->AbortCode();
      sdo->Reset();
      if (!u.optional) {
        Fail(n.node, "SDO upload of " + HexText(u.index, 4) + ":" + std::to_string(u.sub) +
                         " failed: " + std::string(canopen::ToString(code)) + " (" +
                         HexText(static_cast<std::uint32_t>(code), 8) + ")");
        return;
      }
      ++n.upload;
      continue;
    }
    if (u.index == canopen::idx::kDeviceName) {
      const auto d = sdo->Data();
      id.device_name.assign(d.begin(), d.end());
      while (!id.device_name.empty() && id.device_name.back() == '\0') id.device_name.pop_back();
    } else {
      const std::optional<std::uint32_t> v = sdo->Value<std::uint32_t>();
      if (!v) {
        sdo->Reset();
        Fail(n.node, HexText(u.index, 4) + ":" + std::to_string(u.sub) +
                         " did not answer with 4 bytes (UNSIGNED32 expected)");
        return;
      }
      using canopen::identity_sub::kProductCode;
      using canopen::identity_sub::kRevision;
      using canopen::identity_sub::kVendorId;
      const bool identity = u.index == canopen::idx::kIdentity;
      if (u.index == canopen::idx::kDeviceType) id.device_type = *v;
      if (identity && u.sub == kVendorId) id.vendor_id = *v;
      if (identity && u.sub == kProductCode) id.product_code = *v;
      if (identity && u.sub == kRevision) id.revision = *v;
      if (u.index == cia402::idx::kRatedTorque) id.rated_torque_mnm = *v;
    }
    sdo->Reset();
    ++n.upload;
  }

  // Every upload is in: check what the drive says it is against its EDS.
  const auto eds_type = n.image->Get<std::uint32_t>(canopen::idx::kDeviceType, 0).value_or(0);
  if ((id.device_type & 0xFFFFU) != kCia402Profile) {
    Fail(n.node, "device type " + HexText(id.device_type, 8) +
                     " is not a CiA 402 drive (expected profile 0x0192 in the low 16 bits)");
    return;
  }
  if (eds_type != 0 && id.device_type != eds_type) {
    Fail(n.node, "device type " + HexText(id.device_type, 8) + " differs from its EDS (" +
                     HexText(eds_type, 8) + ", " + n.entry.eds + ")");
    return;
  }
  const auto eds_vendor =
      n.image->Get<std::uint32_t>(canopen::idx::kIdentity, canopen::identity_sub::kVendorId)
          .value_or(0);
  const auto eds_product =
      n.image->Get<std::uint32_t>(canopen::idx::kIdentity, canopen::identity_sub::kProductCode)
          .value_or(0);
  if (eds_vendor != 0 && id.vendor_id != eds_vendor) {
    Fail(n.node, "vendor id " + HexText(id.vendor_id, 8) + " differs from its EDS (" +
                     HexText(eds_vendor, 8) + ")");
    return;
  }
  if (eds_product != 0 && id.product_code != eds_product) {
    Fail(n.node, "product code " + HexText(id.product_code, 8) + " differs from its EDS (" +
                     HexText(eds_product, 8) + ")");
    return;
  }
  // Every torque on the bus is in per mille of 0x6076: a drive whose rating differs from the
  // bus map's would turn each command into the wrong joint torque.
  if (id.rated_torque_mnm != n.entry.rated_torque_mnm) {
    Fail(n.node, "motor rated torque 0x6076 = " + std::to_string(id.rated_torque_mnm) +
                     " mN m, but the bus map says " + std::to_string(n.entry.rated_torque_mnm) +
                     " mN m: every torque command would be scaled wrongly");
    return;
  }
  QueueConfiguration(n);
  n.step = NodeRun::Step::kConfigure;
}

void DriveBringup::QueueConfiguration(NodeRun& n) {
  using canopen::PdoConfig;
  using canopen::PdoDirection;
  using canopen::SdoWriteItem;
  const auto [period_value, period_exp] = InterpolationPeriod(options_.cycle_period_us);
  // 0x1017 first: the master's consumer (3 periods) runs from the boot-up on, and a drive whose
  // EDS default is 0 sends no heartbeat until told to.
  std::vector<SdoWriteItem> writes = {
      {canopen::idx::kProducerHeartbeat, 0, options_.drive_heartbeat_ms, 2},
      {cia402::idx::kModesOfOperation, 0, static_cast<std::uint8_t>(cia402::mode::kCst), 1},
      {cia402::idx::kInterpolationPeriod, 1, period_value, 1},
      {cia402::idx::kInterpolationPeriod, 2, static_cast<std::uint8_t>(period_exp), 1},
      {cia402::idx::kAbortConnectionOption, 0,
       static_cast<std::uint16_t>(options_.abort_connection_option), 2},
  };
  if (n.image->Find(cia402::idx::kQuickStopOption, 0) != nullptr) {
    writes.push_back({cia402::idx::kQuickStopOption, 0,
                      static_cast<std::uint16_t>(options_.quick_stop_option), 2});
  }
  if (n.image->Find(cia402::idx::kSyncTimeout, 0) != nullptr) {
    std::uint16_t sync_ms = 0;
    if (options_.sync_timeout_ms) {
      sync_ms = *options_.sync_timeout_ms;
    } else if (n.entry.pdos.rpdo[0] && n.entry.pdos.rpdo[0]->event_timer_ms) {
      sync_ms = options_.rpdo_timeout_ms.value_or(*n.entry.pdos.rpdo[0]->event_timer_ms);
    }
    writes.push_back({cia402::idx::kSyncTimeout, 0, sync_ms, 2});
  }
  if (options_.master_node_id != 0 && options_.master_heartbeat_ms != 0) {
    const std::uint32_t timeout_ms = options_.heartbeat_timeout_ms != 0
                                         ? options_.heartbeat_timeout_ms
                                         : 3U * options_.master_heartbeat_ms;
    const std::uint32_t consumer =
        static_cast<std::uint32_t>(options_.master_node_id) << 16U | timeout_ms;  // <= 0xFFFF
    writes.push_back({canopen::idx::kConsumerHeartbeat, 1, consumer, 4});
  }
  // PDOs the EDS has on but the bus map does not use are switched off (COB-ID bit 31).
  for (unsigned i = 0; i < 4; ++i) {
    for (const bool rx : {true, false}) {
      const auto& layout = rx ? n.entry.pdos.rpdo[i] : n.entry.pdos.tpdo[i];
      const std::uint16_t comm =
          canopen::PdoCommIndex(rx ? PdoDirection::kRpdo : PdoDirection::kTpdo, i + 1);
      if (layout) continue;
      const auto cob = n.image->Get<std::uint32_t>(comm, canopen::pdo_comm_sub::kCobId);
      if (cob && (*cob & canopen::kCobIdInvalid) == 0U) {
        writes.push_back({comm, canopen::pdo_comm_sub::kCobId, *cob | canopen::kCobIdInvalid, 4});
      }
    }
  }
  for (const SdoWriteItem& w : writes) {
    if (!master_.QueueSdoWrite(n.node, w)) {
      throw std::runtime_error("bring-up: node " + std::to_string(n.node) +
                               ": SDO write queue too small for the configuration");
    }
  }
  // The bus map's PDOs, each with the CiA 301 remap procedure (queued by the master).
  for (unsigned i = 0; i < 4; ++i) {
    for (const bool rx : {true, false}) {
      const auto& layout = rx ? n.entry.pdos.rpdo[i] : n.entry.pdos.tpdo[i];
      if (!layout) continue;
      PdoConfig cfg;
      cfg.cob_id = (rx ? 0x200U : 0x180U) + 0x100U * i + n.node;
      cfg.transmission_type = layout->transmission;
      cfg.mapping = layout->mapping;
      cfg.event_timer_ms = layout->event_timer_ms;
      if (rx && layout->event_timer_ms && options_.rpdo_timeout_ms) {
        cfg.event_timer_ms = options_.rpdo_timeout_ms;
      }
      master_.ConfigureRemotePdo(n.node, rx ? PdoDirection::kRpdo : PdoDirection::kTpdo, i + 1,
                                 cfg);
    }
  }
}

BringupPhase DriveBringup::Step(std::int64_t now_ns) {
  if (phase_ == BringupPhase::kDone || phase_ == BringupPhase::kFailed) return phase_;
  if (phase_start_ns_ < 0) {
    phase_start_ns_ = now_ns;
    for (auto& n : nodes_) {
      n->boots_at_start = master_.Node(n->node).boot_count;
      if (options_.reset_communication) {
        master_.SendNmt(canopen::NmtCommand::kResetCommunication, n->node);
      }
    }
  }
  const std::int64_t in_phase = now_ns - phase_start_ns_;

  switch (phase_) {
    case BringupPhase::kWaitBoot: {
      bool all = true;
      for (auto& n : nodes_) {
        const canopen::MasterNodeStatus& st = master_.Node(n->node);
        // After our reset, a fresh boot-up; without it, any sign of life will do.
        const bool up = options_.reset_communication ? st.boot_count > n->boots_at_start
                                                     : (st.booted || st.heard);
        if (n->step == NodeRun::Step::kBoot && up) {
          n->step = NodeRun::Step::kIdentify;
        }
        all = all && n->step != NodeRun::Step::kBoot;
      }
      if (all) {
        phase_ = BringupPhase::kConfiguring;
        phase_start_ns_ = now_ns;
        return Step(now_ns);
      }
      if (in_phase > options_.boot_timeout_ns) {
        for (auto& n : nodes_) {
          if (n->step == NodeRun::Step::kBoot) {
            Fail(n->node, "no boot-up (" + HexText(0x700U + n->node, 3) + "#00) within " +
                              Ms(options_.boot_timeout_ns) + ": drive absent or not powered");
            break;
          }
        }
      }
      return phase_;
    }
    case BringupPhase::kConfiguring: {
      bool all = true;
      for (auto& n : nodes_) {
        // Heartbeats are supervised once 0x1017 is confirmed written (kVerify on): before that a
        // drive whose EDS default is 0 rightly sends none.
        const bool producing =
            n->step == NodeRun::Step::kVerify || n->step == NodeRun::Step::kReady;
        if (producing && master_.Node(n->node).heartbeat_lost) {
          Fail(n->node, "heartbeat lost during configuration");
          return phase_;
        }
        if (n->step == NodeRun::Step::kIdentify) StepIdentify(*n, now_ns);
        if (phase_ == BringupPhase::kFailed) return phase_;
        if (n->step == NodeRun::Step::kConfigure) {
          const canopen::SdoQueueStatus q = master_.QueueStatus(n->node);
          if (q.failed) {
            Fail(n->node, "SDO write " + HexText(q.failed_item.index, 4) + ":" +
                              std::to_string(q.failed_item.sub) + " = " +
                              HexText(q.failed_item.value, 2 * q.failed_item.size) +
                              " refused: " + std::string(canopen::ToString(q.failed_code)) + " (" +
                              HexText(static_cast<std::uint32_t>(q.failed_code), 8) + ")");
            return phase_;
          }
          if (q.pending == 0) n->step = NodeRun::Step::kVerify;
        }
        if (n->step == NodeRun::Step::kVerify) {
          canopen::SdoClient* sdo = master_.Sdo(n->node);
          if (!n->upload_started) {
            n->upload_started = sdo->StartUpload(cia402::idx::kModesDisplay, 0, now_ns);
          } else if (sdo->State() != SdoClientState::kBusy) {
            n->upload_started = false;
            const auto mode = sdo->Value<std::int8_t>();
            const bool aborted = sdo->State() == SdoClientState::kAborted;
            const SdoAbortCode code = sdo->AbortCode();
            sdo->Reset();
            if (aborted) {
              Fail(n->node, "SDO upload of 0x6061 failed: " + std::string(canopen::ToString(code)));
              return phase_;
            }
            if (!mode || *mode != cia402::mode::kCst) {
              Fail(n->node, "modes of operation display 0x6061 = " +
                                (mode ? std::to_string(*mode) : std::string("?")) +
                                " after writing 0x6060 = 10 (cyclic synchronous torque)");
              return phase_;
            }
            n->step = NodeRun::Step::kVerifyStatus;
          }
        }
        // 0x6041: a drive already in Fault is refused here, before any drive is started (the
        // walk would refuse it too, but only after NMT start), unless fault reset is allowed.
        if (n->step == NodeRun::Step::kVerifyStatus) {
          canopen::SdoClient* sdo = master_.Sdo(n->node);
          if (!n->upload_started) {
            n->upload_started = sdo->StartUpload(cia402::idx::kStatusword, 0, now_ns);
          } else if (sdo->State() != SdoClientState::kBusy) {
            n->upload_started = false;
            const auto sw = sdo->Value<std::uint16_t>();
            const bool aborted = sdo->State() == SdoClientState::kAborted;
            const SdoAbortCode code = sdo->AbortCode();
            sdo->Reset();
            if (aborted || !sw) {
              Fail(n->node, "SDO upload of 0x6041 failed: " + std::string(canopen::ToString(code)));
              return phase_;
            }
            const auto state = cia402::StateFromStatusword(*sw);
            const bool faulted =
                state == cia402::State::kFault || state == cia402::State::kFaultReactionActive;
            if (faulted && !options_.allow_fault_reset) {
              const canopen::MasterNodeStatus& st = master_.Node(n->node);
              Fail(n->node,
                   "in Fault (statusword " + HexText(*sw, 4) + ", last EMCY " +
                       (st.emcy_count > 0 ? HexText(st.last_emcy.code, 4) : std::string("none")) +
                       "); fault reset is not allowed by the configuration");
              return phase_;
            }
            n->step = NodeRun::Step::kReady;
          }
        }
        all = all && n->step == NodeRun::Step::kReady;
      }
      if (all) {
        // Every check passed on every drive: only now may any drive be started.
        for (auto& n : nodes_) master_.SendNmt(canopen::NmtCommand::kStart, n->node);
        phase_ = BringupPhase::kStarting;
        phase_start_ns_ = now_ns;
      } else if (in_phase > options_.configure_timeout_ns) {
        for (auto& n : nodes_) {
          if (n->step != NodeRun::Step::kReady) {
            Fail(n->node, "configuration not finished within " + Ms(options_.configure_timeout_ns));
            break;
          }
        }
      }
      return phase_;
    }
    case BringupPhase::kStarting: {
      bool all = true;
      for (auto& n : nodes_) {
        all = all && master_.Node(n->node).state == NmtState::kOperational;
      }
      if (all) {
        phase_ = BringupPhase::kEnabling;
        phase_start_ns_ = now_ns;
        for (auto& n : nodes_) {
          n->image->Set<std::int16_t>(cia402::idx::kTargetTorque, 0, 0);
          n->tpdo1_at_cycle = master_.TpdoStatus(n->node, 1).received;
        }
        return Step(now_ns);
      }
      if (in_phase > options_.start_timeout_ns) {
        for (auto& n : nodes_) {
          if (master_.Node(n->node).state != NmtState::kOperational) {
            Fail(n->node, "not operational within " + Ms(options_.start_timeout_ns) +
                              " of NMT start (heartbeat state " +
                              std::string(canopen::ToString(master_.Node(n->node).state)) + ")");
            break;
          }
        }
      }
      return phase_;
    }
    case BringupPhase::kEnabling: {
      bool all = true;
      for (auto& n : nodes_) {
        const canopen::MasterNodeStatus& st = master_.Node(n->node);
        if (st.heartbeat_lost || st.state != NmtState::kOperational) {
          Fail(n->node, "left operational during enable (heartbeat " +
                            std::string(st.heartbeat_lost ? "lost" : "state ") +
                            std::string(st.heartbeat_lost ? "" : canopen::ToString(st.state)) +
                            ")");
          return phase_;
        }
        const bool have_status = master_.TpdoStatus(n->node, 1).received > 0;
        const std::uint16_t sw =
            n->image->Get<std::uint16_t>(cia402::idx::kStatusword, 0).value_or(0);
        identities_[n->identity_index].statusword = sw;
        const auto state = cia402::StateFromStatusword(sw);
        if (have_status && state == cia402::State::kFault && !options_.allow_fault_reset) {
          Fail(n->node,
               "in Fault (statusword " + HexText(sw, 4) + ", last EMCY " +
                   (st.emcy_count > 0 ? HexText(st.last_emcy.code, 4) : std::string("none")) +
                   "); fault reset is not allowed by the configuration");
          return phase_;
        }
        const bool enabled = have_status && state == cia402::State::kOperationEnabled;
        all = all && enabled;
        const std::uint16_t cw =
            have_status ? cia402::NextControlword(sw, n->last_cw, {options_.allow_fault_reset})
                        : std::uint16_t{0x0000};
        n->image->Set<std::uint16_t>(cia402::idx::kControlword, 0, cw);
        n->last_cw = cw;
      }
      if (all) {
        phase_ = BringupPhase::kDone;
        return phase_;
      }
      if (in_phase > options_.enable_timeout_ns) {
        for (auto& n : nodes_) {
          const std::uint16_t sw =
              n->image->Get<std::uint16_t>(cia402::idx::kStatusword, 0).value_or(0);
          const auto state = cia402::StateFromStatusword(sw);
          if (state != cia402::State::kOperationEnabled) {
            Fail(n->node, "not in Operation enabled within " + Ms(options_.enable_timeout_ns) +
                              " (statusword " + HexText(sw, 4) + ", " +
                              std::string(state ? cia402::ToString(*state) : "unknown state") +
                              ")");
            break;
          }
        }
      }
      return phase_;
    }
    case BringupPhase::kDone:
    case BringupPhase::kFailed: break;
  }
  return phase_;
}

bool DriveBringup::CycleDue(std::int64_t now_ns, bool lock_step) const noexcept {
  if (phase_ != BringupPhase::kEnabling) return false;
  if (last_cycle_ns_ < 0) return true;
  if (now_ns - last_cycle_ns_ >= static_cast<std::int64_t>(options_.cycle_period_us) * 1000) {
    return true;
  }
  if (!lock_step) return false;
  for (const auto& n : nodes_) {
    if (master_.TpdoStatus(n->node, 1).received <= n->tpdo1_at_cycle) return false;
  }
  return true;
}

void DriveBringup::CycleSent(std::int64_t now_ns) noexcept {
  last_cycle_ns_ = now_ns;
  ++cycles_;
  for (auto& n : nodes_) n->tpdo1_at_cycle = master_.TpdoStatus(n->node, 1).received;
}

}  // namespace exo::hil
