#include <algorithm>
#include <string>

#include "canopen_entry_checks.hpp"
#include "exo/hil/canopen/emcy.hpp"
#include "exo/hil/canopen/objects.hpp"
#include "exo/hil/canopen/pdo_service.hpp"
#include "exo/hil/hex_text.hpp"

namespace exo::hil::canopen {
namespace {

constexpr std::int64_t kNsPer100Us = 100'000;
constexpr std::int64_t kNsPerMs = 1'000'000;
constexpr std::uint16_t kNoSlot = 0xFFFF;

/// Transmission types (CiA 301 table 71).
constexpr std::uint8_t kLastSynchronousType = 240;  ///< 0..240: synchronous
constexpr std::uint8_t kSyncRtrType = 252;          ///< sampled at SYNC, sent on RTR
constexpr std::uint8_t kFirstEventType = 254;       ///< 254/255: event-driven

}  // namespace

struct PdoService::Rpdo {
  unsigned number = 0;
  std::uint16_t comm = 0;       // communication parameter index
  std::uint16_t map_index = 0;  // mapping parameter index
  bool valid = false;
  std::uint32_t cob = 0;  // 0x14xx:1 as loaded
  std::uint8_t trans = 0;
  PdoMap map;
  bool pending = false;  // synchronous data latched, written at the next SYNC
  std::array<std::uint8_t, kMaxPdoBytes> buf{};
  bool length_error = false;
};

struct PdoService::Tpdo {
  unsigned number = 0;
  std::uint16_t comm = 0;
  std::uint16_t map_index = 0;
  bool valid = false;
  std::uint32_t cob = 0;
  bool rtr_allowed = false;
  std::uint8_t trans = 0;
  std::int64_t inhibit_ns = 0;
  std::int64_t event_ns = 0;
  std::uint8_t sync_start = 0;
  PdoMap map;
  std::uint8_t countdown = 0;  // SYNCs until the next synchronous transmission
  bool waiting_start = false;  // waiting for the SYNC whose counter is sync_start
  bool requested = false;
  bool sent_once = false;
  std::int64_t last_tx_ns = 0;
  std::int64_t event_due_ns = 0;
  bool has_last = false;  // `last` holds the payload sent last (change detection)
  std::array<std::uint8_t, kMaxPdoBytes> last{};
  bool sampled_valid = false;  // type 252: `sampled` holds the data of the last SYNC
  std::array<std::uint8_t, kMaxPdoBytes> sampled{};
};

PdoService::PdoService(ObjectDictionary& od, FrameSink& sink, PdoErrorListener* listener)
    : od_(od), sink_(sink), listener_(listener) {
  using detail::RequireEntryType;
  tpdo_by_number_.assign(kMaxPdoNumber + 1, kNoSlot);
  for (unsigned n = 1; n <= kMaxPdoNumber; ++n) {
    for (const PdoDirection d : {PdoDirection::kRpdo, PdoDirection::kTpdo}) {
      const std::uint16_t comm = PdoCommIndex(d, n);
      const std::uint16_t map = PdoMapIndex(d, n);
      if (od_.FindObject(comm) == nullptr) continue;
      RequireEntryType(od_, comm, pdo_comm_sub::kCobId, DataType::kUnsigned32, true);
      RequireEntryType(od_, comm, pdo_comm_sub::kTransmissionType, DataType::kUnsigned8, true);
      RequireEntryType(od_, comm, pdo_comm_sub::kInhibitTime, DataType::kUnsigned16, false);
      RequireEntryType(od_, comm, pdo_comm_sub::kEventTimer, DataType::kUnsigned16, false);
      RequireEntryType(od_, comm, pdo_comm_sub::kSyncStart, DataType::kUnsigned8, false);
      if (od_.FindObject(map) == nullptr) {
        throw OdError("SlaveNode: PDO communication object " + EntryText(comm, 0) +
                      " has no mapping object " + EntryText(map, 0));
      }
      RequireEntryType(od_, map, 0, DataType::kUnsigned8, true);
      for (unsigned s = 1; s <= kMaxPdoEntries; ++s) {
        RequireEntryType(od_, map, static_cast<std::uint8_t>(s), DataType::kUnsigned32, false);
      }
      if (d == PdoDirection::kRpdo) {
        Rpdo r;
        r.number = n;
        r.comm = comm;
        r.map_index = map;
        rpdos_.push_back(r);
      } else {
        Tpdo t;
        t.number = n;
        t.comm = comm;
        t.map_index = map;
        tpdo_by_number_[n] = static_cast<std::uint16_t>(tpdos_.size());
        tpdos_.push_back(t);
      }
    }
  }
  rpdo_by_id_.fill(kNoSlot);
  tpdo_by_id_.fill(kNoSlot);
}

PdoService::~PdoService() = default;

std::size_t PdoService::RpdoCount() const noexcept { return rpdos_.size(); }
std::size_t PdoService::TpdoCount() const noexcept { return tpdos_.size(); }

// ---- configuration from the dictionary ----

void PdoService::Reload(std::int64_t now_ns) noexcept {
  for (Rpdo& r : rpdos_) ReloadRpdo(r);
  for (Tpdo& t : tpdos_) ReloadTpdo(t, now_ns);
  RebuildIdTables();
}

void PdoService::ReloadRpdo(Rpdo& r) noexcept {
  r.cob = od_.Get<std::uint32_t>(r.comm, pdo_comm_sub::kCobId).value_or(kCobIdInvalid);
  r.trans = od_.Get<std::uint8_t>(r.comm, pdo_comm_sub::kTransmissionType).value_or(0);
  r.valid = (r.cob & kCobIdInvalid) == 0;
  r.pending = false;
  r.map = PdoMap{};
  if (r.valid &&
      CompilePdoMapFromOd(od_, r.map_index, PdoDirection::kRpdo, r.map) != SdoAbortCode::kNone) {
    r.valid = false;
    ++stats_.mapping_errors;
  }
  if (r.length_error) {
    r.length_error = false;
    --length_errors_;
  }
}

void PdoService::RestartTpdo(Tpdo& t, std::int64_t now_ns) const noexcept {
  t.countdown = t.trans >= 1 && t.trans <= kLastSynchronousType ? t.trans : 0;
  t.waiting_start = sync_counter_ && t.sync_start != 0;
  t.requested = false;
  t.sent_once = false;
  t.has_last = false;
  t.sampled_valid = false;
  t.event_due_ns = now_ns + t.event_ns;
}

void PdoService::ReloadTpdo(Tpdo& t, std::int64_t now_ns) noexcept {
  t.cob = od_.Get<std::uint32_t>(t.comm, pdo_comm_sub::kCobId).value_or(kCobIdInvalid);
  t.trans = od_.Get<std::uint8_t>(t.comm, pdo_comm_sub::kTransmissionType).value_or(0);
  t.inhibit_ns = static_cast<std::int64_t>(
                     od_.Get<std::uint16_t>(t.comm, pdo_comm_sub::kInhibitTime).value_or(0)) *
                 kNsPer100Us;
  t.event_ns = static_cast<std::int64_t>(
                   od_.Get<std::uint16_t>(t.comm, pdo_comm_sub::kEventTimer).value_or(0)) *
               kNsPerMs;
  t.sync_start = od_.Get<std::uint8_t>(t.comm, pdo_comm_sub::kSyncStart).value_or(0);
  t.valid = (t.cob & kCobIdInvalid) == 0;
  t.rtr_allowed = (t.cob & kCobIdNoRtr) == 0;
  t.map = PdoMap{};
  if (t.valid &&
      CompilePdoMapFromOd(od_, t.map_index, PdoDirection::kTpdo, t.map) != SdoAbortCode::kNone) {
    t.valid = false;
    ++stats_.mapping_errors;
  }
  RestartTpdo(t, now_ns);
  if (operational_ && t.trans >= kFirstEventType) t.requested = true;
}

void PdoService::RebuildIdTables() noexcept {
  rpdo_by_id_.fill(kNoSlot);
  tpdo_by_id_.fill(kNoSlot);
  for (std::size_t i = 0; i < rpdos_.size(); ++i) {
    if (rpdos_[i].valid) rpdo_by_id_[rpdos_[i].cob & kCobIdMask11] = static_cast<std::uint16_t>(i);
  }
  for (std::size_t i = 0; i < tpdos_.size(); ++i) {
    if (tpdos_[i].valid) tpdo_by_id_[tpdos_[i].cob & kCobIdMask11] = static_cast<std::uint16_t>(i);
  }
}

// ---- SDO write rules ----

SdoAbortCode PdoService::ValidateComm(PdoDirection d, std::uint16_t comm, std::uint8_t sub,
                                      std::uint32_t v, std::uint16_t map_index) const noexcept {
  const bool rx = d == PdoDirection::kRpdo;
  const std::uint32_t cur =
      od_.Get<std::uint32_t>(comm, pdo_comm_sub::kCobId).value_or(kCobIdInvalid);
  const bool cur_valid = (cur & kCobIdInvalid) == 0;
  switch (sub) {
    case pdo_comm_sub::kCobId: {
      const bool new_valid = (v & kCobIdInvalid) == 0;
      if (!Is11BitCobIdEntry(v)) return SdoAbortCode::kValueRangeExceeded;
      const std::uint32_t id = v & kCobIdMask11;
      if (new_valid && IsRestrictedCobId(id)) return SdoAbortCode::kValueRangeExceeded;
      if (cur_valid && new_valid && id != (cur & kCobIdMask11)) {
        return SdoAbortCode::kValueRangeExceeded;
      }
      if (!cur_valid && new_valid) {
        PdoMap m;
        return CompilePdoMapFromOd(od_, map_index, d, m);
      }
      return SdoAbortCode::kNone;
    }
    case pdo_comm_sub::kTransmissionType:
      if (rx) {
        return v <= kLastSynchronousType || v >= kFirstEventType
                   ? SdoAbortCode::kNone
                   : SdoAbortCode::kValueRangeExceeded;
      }
      return v <= kLastSynchronousType || v >= kSyncRtrType ? SdoAbortCode::kNone
                                                            : SdoAbortCode::kValueRangeExceeded;
    case pdo_comm_sub::kInhibitTime:
      if (!rx && cur_valid) return SdoAbortCode::kWrongDeviceState;
      return SdoAbortCode::kNone;
    case pdo_comm_sub::kSyncStart:
      if (!rx && cur_valid) return SdoAbortCode::kWrongDeviceState;
      return v <= kLastSynchronousType ? SdoAbortCode::kNone : SdoAbortCode::kValueRangeExceeded;
    default: return SdoAbortCode::kNone;
  }
}

SdoAbortCode PdoService::ValidateMap(PdoDirection d, std::uint16_t map_index, std::uint8_t sub,
                                     std::uint32_t v, std::uint16_t comm) const noexcept {
  const bool valid = (od_.Get<std::uint32_t>(comm, pdo_comm_sub::kCobId).value_or(kCobIdInvalid) &
                      kCobIdInvalid) == 0;
  if (valid) return SdoAbortCode::kWrongDeviceState;
  if (sub == 0) {
    PdoMap m;
    return CompilePdoMapFromOd(od_, map_index, d, m, static_cast<std::uint8_t>(v));
  }
  if (od_.Get<std::uint8_t>(map_index, 0).value_or(0) != 0) return SdoAbortCode::kWrongDeviceState;
  if (v == 0) return SdoAbortCode::kNone;  // clearing an unused entry
  PdoMapItem item;
  return CheckMappingWord(od_, v, d, item);
}

SdoAbortCode PdoService::ValidateWrite(std::uint16_t index, std::uint8_t sub,
                                       std::uint32_t value) const noexcept {
  // A communication parameter's mapping parameter lies 0x200 above it.
  constexpr std::uint16_t kMapOffset = idx::kRpdoMapFirst - idx::kRpdoCommFirst;
  const auto map_of = static_cast<std::uint16_t>(index + kMapOffset);
  const auto comm_of = static_cast<std::uint16_t>(index - kMapOffset);
  if (IsRpdoComm(index)) return ValidateComm(PdoDirection::kRpdo, index, sub, value, map_of);
  if (IsRpdoMap(index)) return ValidateMap(PdoDirection::kRpdo, index, sub, value, comm_of);
  if (IsTpdoComm(index)) return ValidateComm(PdoDirection::kTpdo, index, sub, value, map_of);
  if (IsTpdoMap(index)) return ValidateMap(PdoDirection::kTpdo, index, sub, value, comm_of);
  return SdoAbortCode::kNone;
}

void PdoService::Written(std::uint16_t index, std::int64_t now_ns) noexcept {
  if (!IsPdoParameter(index)) return;
  // PDO number n: its parameters sit at 0x1400/0x1600/0x1800/0x1A00 + n - 1.
  const unsigned n = (index & (kMaxPdoNumber - 1U)) + 1U;
  if (index <= idx::kRpdoMapLast) {
    for (Rpdo& r : rpdos_) {
      if (r.number == n) {
        const bool had_error = r.length_error;
        ReloadRpdo(r);
        if (had_error && listener_ != nullptr) listener_->OnRpdoLengthErrorEnded();
      }
    }
  } else if (tpdo_by_number_[n] != kNoSlot) {
    ReloadTpdo(tpdos_[tpdo_by_number_[n]], now_ns);
  }
  RebuildIdTables();
}

// ---- NMT ----

void PdoService::SetOperational(bool operational, std::int64_t now_ns) noexcept {
  if (operational == operational_) return;
  operational_ = operational;
  if (!operational) {
    for (Rpdo& r : rpdos_) r.pending = false;
    return;
  }
  for (Tpdo& t : tpdos_) {
    RestartTpdo(t, now_ns);
    if (t.valid && t.trans >= kFirstEventType) t.requested = true;
  }
}

// ---- frames ----

void PdoService::HandleFrame(const CanFrame& frame, std::int64_t now_ns) noexcept {
  if (frame.id > kCobIdMask11) return;
  if (!frame.remote && rpdo_by_id_[frame.id] != kNoSlot) {
    HandleRpdo(rpdos_[rpdo_by_id_[frame.id]], frame);
  } else if (frame.remote && tpdo_by_id_[frame.id] != kNoSlot) {
    HandleRtr(tpdos_[tpdo_by_id_[frame.id]], now_ns);
  }
}

void PdoService::HandleRpdo(Rpdo& r, const CanFrame& f) noexcept {
  if (!operational_) {
    ++stats_.rpdo_dropped_state;
    return;
  }
  if (f.len != r.map.size) {
    ++stats_.rpdo_dropped_length;
    if (!r.length_error) {
      r.length_error = true;
      ++length_errors_;
      const std::array<std::uint8_t, 3> mfr{static_cast<std::uint8_t>(r.cob & 0xFFU),
                                            static_cast<std::uint8_t>((r.cob >> 8) & 0x07U), f.len};
      if (listener_ != nullptr) {
        listener_->OnRpdoLengthError(
            f.len < r.map.size ? emcy::kPdoLength : emcy::kPdoLengthExceeded, mfr);
      }
    }
    return;
  }
  if (r.length_error) {
    r.length_error = false;
    --length_errors_;
    if (listener_ != nullptr) listener_->OnRpdoLengthErrorEnded();
  }
  ++stats_.rpdo_received;
  if (r.trans <= kLastSynchronousType) {
    std::copy_n(f.data.begin(), r.map.size, r.buf.begin());
    r.pending = true;
  } else {
    Unpack(r, f.Payload());
  }
}

void PdoService::Unpack(const Rpdo& r, std::span<const std::uint8_t> data) noexcept {
  const UnpackResult res = UnpackPdo(od_, r.map, data, Origin::kPdo);
  stats_.rpdo_writes_refused += res.refused;
}

void PdoService::LatchSynchronousRpdos() noexcept {
  if (!operational_) return;
  for (Rpdo& r : rpdos_) {
    if (r.valid && r.pending) {
      r.pending = false;
      Unpack(r, std::span<const std::uint8_t>(r.buf.data(), r.map.size));
    }
  }
}

void PdoService::SendSynchronousTpdos(std::uint8_t counter, std::int64_t now_ns) noexcept {
  if (!operational_) return;
  for (Tpdo& t : tpdos_) {
    if (!t.valid) continue;
    if (t.trans == 0) {
      if (t.requested) {
        t.requested = false;
        SendTpdo(t, now_ns);
      }
    } else if (t.trans <= kLastSynchronousType) {
      if (t.waiting_start) {
        if (counter == t.sync_start) {
          t.waiting_start = false;
          t.countdown = t.trans;
          SendTpdo(t, now_ns);
        }
      } else if (--t.countdown == 0) {
        t.countdown = t.trans;
        SendTpdo(t, now_ns);
      }
    } else if (t.trans == kSyncRtrType) {
      PackPdo(od_, t.map, t.sampled);
      t.sampled_valid = true;
    }
  }
}

void PdoService::HandleRtr(Tpdo& t, std::int64_t now_ns) noexcept {
  if (!operational_ || !t.valid || !t.rtr_allowed) return;
  if (t.trans == kSyncRtrType) {
    if (t.sampled_valid) {
      SendTpdoBytes(t, std::span<const std::uint8_t>(t.sampled.data(), t.map.size), now_ns);
    }
    return;
  }
  SendTpdo(t, now_ns);
}

void PdoService::SendTpdoBytes(Tpdo& t, std::span<const std::uint8_t> bytes,
                               std::int64_t now_ns) noexcept {
  const CanFrame f = CanFrame::Classic(t.cob & kCobIdMask11, bytes);
  ++stats_.tpdo_sent;
  (void)sink_.Send(f);
  std::copy_n(bytes.begin(), bytes.size(), t.last.begin());
  t.has_last = true;
  t.sent_once = true;
  t.last_tx_ns = now_ns;
}

void PdoService::SendTpdo(Tpdo& t, std::int64_t now_ns) noexcept {
  std::array<std::uint8_t, kMaxPdoBytes> buf{};
  const std::size_t n = PackPdo(od_, t.map, buf);
  SendTpdoBytes(t, std::span<const std::uint8_t>(buf.data(), n), now_ns);
}

void PdoService::ProcessEventTpdo(Tpdo& t, std::int64_t now_ns) noexcept {
  if (t.sent_once && now_ns - t.last_tx_ns < t.inhibit_ns) return;
  bool due = t.requested || (t.event_ns > 0 && now_ns >= t.event_due_ns);
  std::array<std::uint8_t, kMaxPdoBytes> buf{};
  const std::size_t n = PackPdo(od_, t.map, buf);
  if (!due && t.has_last) {
    due = !std::equal(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n), t.last.begin());
  }
  if (!due) return;
  t.requested = false;
  if (t.event_ns > 0) t.event_due_ns = now_ns + t.event_ns;
  SendTpdoBytes(t, std::span<const std::uint8_t>(buf.data(), n), now_ns);
}

void PdoService::Poll(std::int64_t now_ns) noexcept {
  if (!operational_) return;
  for (Tpdo& t : tpdos_) {
    if (t.valid && t.trans >= kFirstEventType) ProcessEventTpdo(t, now_ns);
  }
}

void PdoService::TriggerTpdo(unsigned n, std::int64_t now_ns) noexcept {
  if (n == 0 || n > kMaxPdoNumber || tpdo_by_number_[n] == kNoSlot) return;
  Tpdo& t = tpdos_[tpdo_by_number_[n]];
  if (!operational_ || !t.valid) return;
  if (t.trans == 0) {
    t.requested = true;
  } else if (t.trans >= kFirstEventType) {
    t.requested = true;
    ProcessEventTpdo(t, now_ns);
  }
}

}  // namespace exo::hil::canopen
