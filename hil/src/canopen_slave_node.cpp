// SlaveNode composes the services of a CiA 301 slave, each a part with one job: NmtSlave (the
// NMT state and its commands), HeartbeatProducer (boot-up and heartbeat frames), EmcyProducer
// (error register, error history, EMCY frames), PdoService (RPDOs and TPDOs), SdoServer and
// HeartbeatConsumer. What is left here is the glue: which object's write goes to which part,
// what an NMT transition does to each part, the SYNC consumer and producer (0x1005, 0x1006,
// 0x1019), the consumer heartbeat entries (0x1016) with the error behaviour 0x1029, and the
// communication error bit that several parts share.
#include <algorithm>
#include <array>
#include <optional>
#include <stdexcept>
#include <string>

#include "canopen_entry_checks.hpp"
#include "exo/hil/canopen/cob_id.hpp"
#include "exo/hil/canopen/emcy_producer.hpp"
#include "exo/hil/canopen/heartbeat_producer.hpp"
#include "exo/hil/canopen/nmt_slave.hpp"
#include "exo/hil/canopen/objects.hpp"
#include "exo/hil/canopen/pdo_service.hpp"
#include "exo/hil/canopen/sdo.hpp"
#include "exo/hil/canopen/slave_node.hpp"
#include "exo/hil/canopen/sync.hpp"

namespace exo::hil::canopen {
namespace {

constexpr std::int64_t kNsPerUs = 1'000;
constexpr std::int64_t kNsPerMs = 1'000'000;
/// Highest sub-index of the consumer heartbeat object 0x1016.
constexpr unsigned kMaxConsumerSub = 0xFE;
/// Values of 0x1029:1 (communication error behaviour); 1 = no state change.
constexpr std::uint8_t kOnErrorEnterPreOperational = 0;
constexpr std::uint8_t kOnErrorEnterStopped = 2;

/// Passes frames on to the owner's sink and counts the ones it refuses.
class CountingSink final : public FrameSink {
 public:
  explicit CountingSink(FrameSink& sink) noexcept : sink_(sink) {}
  SendStatus Send(const CanFrame& frame) noexcept override {
    const SendStatus s = sink_.Send(frame);
    if (s != SendStatus::kOk) ++refused_;
    return s;
  }
  [[nodiscard]] std::uint64_t Refused() const noexcept { return refused_; }

 private:
  FrameSink& sink_;
  std::uint64_t refused_ = 0;
};

/// Checks the objects the node itself reads (the parts check theirs); returns `od`.
ObjectDictionary& CheckNodeObjects(ObjectDictionary& od) {
  using detail::RequireEntryType;
  RequireEntryType(od, idx::kDeviceType, 0, DataType::kUnsigned32, true);
  if (od.FindObject(idx::kIdentity) == nullptr) {
    throw OdError("SlaveNode: mandatory object 0x1018 (identity) is missing");
  }
  RequireEntryType(od, idx::kIdentity, identity_sub::kVendorId, DataType::kUnsigned32, true);
  RequireEntryType(od, idx::kCobIdSync, 0, DataType::kUnsigned32, false);
  RequireEntryType(od, idx::kCommunicationCycle, 0, DataType::kUnsigned32, false);
  RequireEntryType(od, idx::kProducerHeartbeat, 0, DataType::kUnsigned16, false);
  RequireEntryType(od, idx::kSyncCounterOverflow, 0, DataType::kUnsigned8, false);
  RequireEntryType(od, idx::kErrorBehaviour, kErrorBehaviourCommunicationSub, DataType::kUnsigned8,
                   false);
  if (od.FindObject(idx::kConsumerHeartbeat) != nullptr) {
    for (unsigned s = 1; s <= kMaxConsumerSub; ++s) {
      RequireEntryType(od, idx::kConsumerHeartbeat, static_cast<std::uint8_t>(s),
                       DataType::kUnsigned32, false);
    }
  }
  return od;
}

}  // namespace

class SlaveNode::Impl final : public SdoWriteObserver, public PdoErrorListener {
 public:
  Impl(ObjectDictionary& od, std::uint8_t node_id, FrameSink& sink, const SlaveOptions& options);

  SdoAbortCode Validate(std::uint32_t pos, std::span<const std::uint8_t> data) noexcept override;
  void Written(std::uint32_t pos) noexcept override;
  void OnRpdoLengthError(std::uint16_t emcy_code,
                         std::span<const std::uint8_t> manufacturer) noexcept override {
    SignalError(emcy_code, error_register::kCommunication, manufacturer);
  }
  void OnRpdoLengthErrorEnded() noexcept override { ClearCommIfNone(); }

  void Start(std::int64_t now_ns) noexcept;
  void HandleFrame(const CanFrame& f, std::int64_t now_ns) noexcept;
  void Poll(std::int64_t now_ns) noexcept;
  SendStatus SignalError(std::uint16_t code, std::uint8_t bits,
                         std::span<const std::uint8_t> mfr) noexcept {
    return emcy_.Signal(code, bits, mfr, EmcyAllowed(), now_ns_);
  }
  SendStatus ClearError(std::uint8_t bits) noexcept {
    return emcy_.Clear(bits, EmcyAllowed(), now_ns_);
  }
  void TriggerTpdo(unsigned n) noexcept { pdo_.TriggerTpdo(n, now_ns_); }
  [[nodiscard]] const SlaveStats& Stats() const noexcept;

  ObjectDictionary& od_;
  std::uint8_t node_;
  CountingSink sink_;  // every frame but the SDO server's (tx_failed counts these)
  SdoServer sdo_;
  HeartbeatConsumer consumer_;
  NmtSlave nmt_;
  HeartbeatProducer heartbeat_;
  EmcyProducer emcy_;
  PdoService pdo_;
  NmtHook nmt_hook_;
  SyncHook sync_hook_;
  HeartbeatHook heartbeat_hook_;

 private:
  [[nodiscard]] bool EmcyAllowed() const noexcept {
    return nmt_.PoweredOn() && nmt_.ServesSdoSyncEmcy();
  }
  void ReloadAll() noexcept;
  void ReloadHeartbeat() noexcept;
  void ReloadConsumer() noexcept;
  void ReloadSync() noexcept;

  void HandleNmt(const CanFrame& f) noexcept;
  void Enter(NmtState s) noexcept;
  void Reset(bool node) noexcept;
  void Boot(NmtState previous, bool reset_node, bool reset_comm) noexcept;
  void HandleSync(const CanFrame& f) noexcept;
  void OnSync(std::uint8_t counter) noexcept;
  void OnHeartbeatEvent(const HeartbeatEvent& ev) noexcept;
  void ClearCommIfNone() noexcept;

  std::int64_t now_ns_ = 0;

  std::uint32_t sync_cob_ = kCobSync;
  std::uint8_t sync_overflow_ = 0;
  bool sync_produce_ = false;
  SyncProducer sync_producer_;
  bool sync_length_error_ = false;
  std::uint64_t sync_received_ = 0;
  std::uint64_t sync_dropped_ = 0;
  std::uint64_t sync_sent_ = 0;

  std::uint64_t sdo_dropped_not_served_ = 0;  // SDO requests while stopped or initialising

  std::array<bool, 128> heartbeat_lost_{};  // per producer node: a timeout is outstanding
  unsigned heartbeat_lost_count_ = 0;

  mutable SlaveStats stats_;  // assembled from the parts by Stats()
};

SlaveNode::Impl::Impl(ObjectDictionary& od, std::uint8_t node_id, FrameSink& sink,
                      const SlaveOptions& options)
    : od_(CheckNodeObjects(od)),
      node_(node_id),
      sink_(sink),
      sdo_(od, node_id, sink, options.sdo_timeout_ns, this),
      nmt_(node_id),
      heartbeat_(node_id, sink_),
      emcy_(od, node_id, sink_),
      pdo_(od, sink_, this) {
  consumer_.SetHook([this](const HeartbeatEvent& ev) { OnHeartbeatEvent(ev); });
}

// ---- configuration from the dictionary ----

void SlaveNode::Impl::ReloadAll() noexcept {
  ReloadHeartbeat();
  ReloadConsumer();
  ReloadSync();
  emcy_.Reload();
  pdo_.Reload(now_ns_);
}

void SlaveNode::Impl::ReloadHeartbeat() noexcept {
  const std::uint16_t ms = od_.Get<std::uint16_t>(idx::kProducerHeartbeat, 0).value_or(0);
  heartbeat_.SetPeriod(static_cast<std::int64_t>(ms) * kNsPerMs, now_ns_);
}

void SlaveNode::Impl::ReloadConsumer() noexcept {
  consumer_.Clear();
  for (unsigned s = 1; s <= kMaxConsumerSub; ++s) {
    const auto v = od_.Get<std::uint32_t>(idx::kConsumerHeartbeat, static_cast<std::uint8_t>(s));
    if (!v) continue;
    const auto node = static_cast<std::uint8_t>((*v >> 16) & 0xFFU);
    const std::int64_t ms = *v & 0xFFFFU;
    if (ValidNodeId(node) && ms != 0) consumer_.Monitor(node, ms * kNsPerMs);
  }
  heartbeat_lost_.fill(false);
  heartbeat_lost_count_ = 0;
}

void SlaveNode::Impl::ReloadSync() noexcept {
  const std::uint32_t cob = od_.Get<std::uint32_t>(idx::kCobIdSync, 0).value_or(kCobSync);
  sync_cob_ = cob & kCobIdMask11;
  sync_overflow_ = od_.Get<std::uint8_t>(idx::kSyncCounterOverflow, 0).value_or(0);
  if (!ValidSyncOverflow(sync_overflow_)) sync_overflow_ = 0;
  const std::int64_t period =
      static_cast<std::int64_t>(od_.Get<std::uint32_t>(idx::kCommunicationCycle, 0).value_or(0)) *
      kNsPerUs;
  sync_produce_ = (cob & kCobIdGenerate) != 0 && period > 0;
  sync_producer_.Configure(sync_cob_, sync_produce_ ? period : 0, sync_overflow_);
  pdo_.SetSyncCounter(sync_overflow_ != 0);
}

// ---- SDO write rules and their effects ----

SdoAbortCode SlaveNode::Impl::Validate(std::uint32_t pos,
                                       std::span<const std::uint8_t> data) noexcept {
  const Entry& e = od_.At(pos);
  const std::uint16_t i = e.index;
  std::uint32_t v = 0;
  for (std::size_t k = 0; k < std::min<std::size_t>(data.size(), 4); ++k) {
    v |= static_cast<std::uint32_t>(data[k]) << (8 * k);
  }
  if (i == idx::kErrorHistory || i == idx::kCobIdEmcy) return emcy_.ValidateWrite(i, e.sub, v);
  if (i == idx::kCobIdSync) {
    if (!Is11BitCobIdEntry(v)) return SdoAbortCode::kValueRangeExceeded;
    return IsRestrictedCobId(v & kCobIdMask11) ? SdoAbortCode::kValueRangeExceeded
                                               : SdoAbortCode::kNone;
  }
  if (i == idx::kConsumerHeartbeat && e.sub >= 1) {
    if ((v & 0xFF000000U) != 0) return SdoAbortCode::kValueRangeExceeded;
    const std::uint32_t node = (v >> 16) & 0xFFU;
    if (node == 0 || (v & 0xFFFFU) == 0) return SdoAbortCode::kNone;
    for (unsigned s = 1; s <= kMaxConsumerSub; ++s) {
      if (s == e.sub) continue;
      const auto other =
          od_.Get<std::uint32_t>(idx::kConsumerHeartbeat, static_cast<std::uint8_t>(s));
      if (other && ((*other >> 16) & 0xFFU) == node && (*other & 0xFFFFU) != 0) {
        return SdoAbortCode::kParameterIncompatible;
      }
    }
    return SdoAbortCode::kNone;
  }
  if (i == idx::kSyncCounterOverflow) {
    if (!ValidSyncOverflow(static_cast<std::uint8_t>(v))) return SdoAbortCode::kValueRangeExceeded;
    return od_.Get<std::uint32_t>(idx::kCommunicationCycle, 0).value_or(0) != 0
               ? SdoAbortCode::kWrongDeviceState
               : SdoAbortCode::kNone;
  }
  return pdo_.ValidateWrite(i, e.sub, v);
}

void SlaveNode::Impl::Written(std::uint32_t pos) noexcept {
  const Entry& e = od_.At(pos);
  const std::uint16_t i = e.index;
  if (i == idx::kProducerHeartbeat) {
    ReloadHeartbeat();
  } else if (i == idx::kConsumerHeartbeat) {
    const bool had_comm_error = heartbeat_lost_count_ != 0;
    ReloadConsumer();
    if (had_comm_error) ClearCommIfNone();
  } else if (i == idx::kCobIdSync || i == idx::kCommunicationCycle ||
             i == idx::kSyncCounterOverflow) {
    ReloadSync();
  } else if (i == idx::kCobIdEmcy || i == idx::kEmcyInhibitTime || i == idx::kErrorHistory) {
    emcy_.Written(i, e.sub);
  } else if (IsPdoParameter(i)) {
    pdo_.Written(i, now_ns_);
  }
}

// ---- NMT ----

void SlaveNode::Impl::Start(std::int64_t now_ns) noexcept {
  now_ns_ = now_ns;
  nmt_.BeginInitialisation();
  ReloadAll();
  Boot(NmtState::kInitialising, false, false);
}

void SlaveNode::Impl::Boot(NmtState previous, bool reset_node, bool reset_comm) noexcept {
  (void)heartbeat_.Send(NmtState::kInitialising, now_ns_);  // boot-up: 0x700 + id, 0x00
  nmt_.CompleteBootUp();
  if (nmt_hook_) nmt_hook_(NmtEvent{previous, nmt_.State(), reset_node, reset_comm});
}

void SlaveNode::Impl::Reset(bool node) noexcept {
  const NmtState previous = nmt_.State();
  if (node) od_.ResetToDefaults(kApplicationAreaFirst, kApplicationAreaLast);
  od_.ResetToDefaults(kCommunicationAreaFirst, kCommunicationAreaLast);
  sdo_.Reset();
  emcy_.Reset();
  sync_length_error_ = false;
  pdo_.SetOperational(false, now_ns_);
  nmt_.BeginInitialisation();
  ReloadAll();
  Boot(previous, node, true);
}

void SlaveNode::Impl::Enter(NmtState s) noexcept {
  const NmtState previous = nmt_.State();
  if (previous == s) return;
  if (s == NmtState::kStopped) {
    sdo_.Reset();
    emcy_.DropQueued();
  }
  nmt_.Enter(s);
  pdo_.SetOperational(s == NmtState::kOperational, now_ns_);
  heartbeat_.OnStateChange(s, now_ns_);
  if (nmt_hook_) nmt_hook_(NmtEvent{previous, s, false, false});
}

void SlaveNode::Impl::HandleNmt(const CanFrame& f) noexcept {
  const std::optional<NmtCommand> command = nmt_.Accept(f);
  if (!command) return;
  switch (*command) {
    case NmtCommand::kStart:
    case NmtCommand::kStop:
    case NmtCommand::kEnterPreOperational: Enter(NmtSlave::TargetState(*command)); break;
    case NmtCommand::kResetNode: Reset(true); break;
    case NmtCommand::kResetCommunication: Reset(false); break;
  }
}

// ---- frames ----

void SlaveNode::Impl::HandleFrame(const CanFrame& f, std::int64_t now_ns) noexcept {
  now_ns_ = now_ns;
  if (!nmt_.PoweredOn() || f.error || f.fd || f.extended) return;
  const std::uint32_t id = f.id;
  if (id == kCobNmt) {
    HandleNmt(f);
    return;
  }
  if (consumer_.HandleFrame(f, now_ns)) return;
  if (!nmt_.ServesSdoSyncEmcy()) {
    if (id == SdoRxId(node_)) ++sdo_dropped_not_served_;
    return;
  }
  if (id == sync_cob_) {
    HandleSync(f);
    return;
  }
  if (id == SdoRxId(node_)) {
    sdo_.HandleFrame(f, now_ns);
    return;
  }
  pdo_.HandleFrame(f, now_ns);
}

void SlaveNode::Impl::HandleSync(const CanFrame& f) noexcept {
  if (f.remote) return;
  const std::uint8_t expected_len = sync_overflow_ != 0 ? 1 : 0;
  if (f.len != expected_len) {
    ++sync_dropped_;
    if (!sync_length_error_) {
      sync_length_error_ = true;
      const std::array<std::uint8_t, 1> mfr{f.len};
      SignalError(emcy::kSyncLength, error_register::kCommunication, mfr);
    }
    return;
  }
  if (sync_length_error_) {
    sync_length_error_ = false;
    ClearCommIfNone();
  }
  OnSync(sync_overflow_ != 0 ? f.data[0] : 0);
}

void SlaveNode::Impl::OnSync(std::uint8_t counter) noexcept {
  ++sync_received_;
  const bool operational = nmt_.ServesPdo();
  if (operational) pdo_.LatchSynchronousRpdos();
  if (sync_hook_) sync_hook_(counter, now_ns_);
  if (operational) pdo_.SendSynchronousTpdos(counter, now_ns_);
}

void SlaveNode::Impl::Poll(std::int64_t now_ns) noexcept {
  now_ns_ = now_ns;
  if (!nmt_.PoweredOn()) return;
  consumer_.Poll(now_ns);
  sdo_.Poll(now_ns);
  heartbeat_.Poll(nmt_.State(), now_ns);
  if (nmt_.State() == NmtState::kStopped) return;
  if (sync_produce_ && sync_producer_.Due(now_ns)) {
    const CanFrame f = sync_producer_.Next(now_ns);
    ++sync_sent_;
    (void)sink_.Send(f);
    OnSync(sync_producer_.Counter());
  }
  (void)emcy_.Poll(now_ns);
  pdo_.Poll(now_ns);
}

// ---- errors shared by several parts ----

void SlaveNode::Impl::ClearCommIfNone() noexcept {
  if (heartbeat_lost_count_ == 0 && !pdo_.HasLengthError() && !sync_length_error_) {
    ClearError(error_register::kCommunication);
  }
}

void SlaveNode::Impl::OnHeartbeatEvent(const HeartbeatEvent& ev) noexcept {
  if (ev.kind == HeartbeatEventKind::kTimeout && !heartbeat_lost_[ev.node]) {
    heartbeat_lost_[ev.node] = true;
    ++heartbeat_lost_count_;
    const std::array<std::uint8_t, 1> mfr{ev.node};
    SignalError(emcy::kHeartbeatError, error_register::kCommunication, mfr);
    if (const auto behaviour =
            od_.Get<std::uint8_t>(idx::kErrorBehaviour, kErrorBehaviourCommunicationSub)) {
      if (*behaviour == kOnErrorEnterPreOperational && nmt_.State() == NmtState::kOperational) {
        Enter(NmtState::kPreOperational);
      } else if (*behaviour == kOnErrorEnterStopped) {
        Enter(NmtState::kStopped);
      }
    }
  } else if (ev.kind == HeartbeatEventKind::kRecovered && heartbeat_lost_[ev.node]) {
    heartbeat_lost_[ev.node] = false;
    --heartbeat_lost_count_;
    ClearCommIfNone();
  }
  if (heartbeat_hook_) heartbeat_hook_(ev);
}

const SlaveStats& SlaveNode::Impl::Stats() const noexcept {
  const NmtSlave::Stats& nmt = nmt_.GetStats();
  const SdoServer::Stats& sdo = sdo_.GetStats();
  const PdoService::Stats& pdo = pdo_.GetStats();
  const EmcyProducer::Stats& emcy = emcy_.GetStats();
  stats_.nmt_commands = nmt.commands;
  stats_.nmt_dropped = nmt.dropped;
  stats_.sdo_requests = sdo.requests;
  stats_.sdo_aborts_sent = sdo.aborts_sent;
  stats_.sdo_dropped = sdo.dropped + sdo_dropped_not_served_;
  stats_.sync_received = sync_received_;
  stats_.sync_dropped = sync_dropped_;
  stats_.rpdo_received = pdo.rpdo_received;
  stats_.rpdo_dropped_length = pdo.rpdo_dropped_length;
  stats_.rpdo_dropped_state = pdo.rpdo_dropped_state;
  stats_.rpdo_writes_refused = pdo.rpdo_writes_refused;
  stats_.tpdo_sent = pdo.tpdo_sent;
  stats_.emcy_sent = emcy.sent;
  stats_.emcy_dropped = emcy.dropped;
  stats_.heartbeats_sent = heartbeat_.Sent();
  stats_.sync_sent = sync_sent_;
  stats_.tx_failed = sink_.Refused();
  stats_.pdo_mapping_errors = pdo.mapping_errors;
  return stats_;
}

// ---- SlaveNode ----

SlaveNode::SlaveNode(ObjectDictionary& od, std::uint8_t node_id, FrameSink& sink,
                     const SlaveOptions& options) {
  if (!ValidNodeId(node_id)) {
    throw std::invalid_argument("SlaveNode: node id " + std::to_string(node_id) +
                                "; expected 1..127");
  }
  impl_ = std::make_unique<Impl>(od, node_id, sink, options);
}
SlaveNode::~SlaveNode() = default;

void SlaveNode::SetNmtHook(NmtHook hook) { impl_->nmt_hook_ = std::move(hook); }
void SlaveNode::SetSyncHook(SyncHook hook) { impl_->sync_hook_ = std::move(hook); }
void SlaveNode::SetHeartbeatHook(HeartbeatHook hook) { impl_->heartbeat_hook_ = std::move(hook); }
void SlaveNode::Start(std::int64_t now_ns) noexcept { impl_->Start(now_ns); }
void SlaveNode::HandleFrame(const CanFrame& frame, std::int64_t now_ns) noexcept {
  impl_->HandleFrame(frame, now_ns);
}
void SlaveNode::Poll(std::int64_t now_ns) noexcept { impl_->Poll(now_ns); }
SendStatus SlaveNode::SignalError(std::uint16_t code, std::uint8_t register_bits,
                                  std::span<const std::uint8_t> manufacturer) noexcept {
  return impl_->SignalError(code, register_bits, manufacturer);
}
SendStatus SlaveNode::ClearError(std::uint8_t register_bits) noexcept {
  return impl_->ClearError(register_bits);
}
void SlaveNode::TriggerTpdo(unsigned n) noexcept { impl_->TriggerTpdo(n); }
NmtState SlaveNode::State() const noexcept { return impl_->nmt_.State(); }
std::uint8_t SlaveNode::NodeId() const noexcept { return impl_->node_; }
const SlaveStats& SlaveNode::Stats() const noexcept { return impl_->Stats(); }
const HeartbeatConsumer& SlaveNode::Consumer() const noexcept { return impl_->consumer_; }
ObjectDictionary& SlaveNode::Od() noexcept { return impl_->od_; }
const ObjectDictionary& SlaveNode::Od() const noexcept { return impl_->od_; }

}  // namespace exo::hil::canopen
