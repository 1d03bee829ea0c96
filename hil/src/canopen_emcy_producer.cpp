#include <algorithm>

#include "canopen_entry_checks.hpp"
#include "exo/hil/canopen/cob_id.hpp"
#include "exo/hil/canopen/emcy_producer.hpp"
#include "exo/hil/canopen/objects.hpp"

namespace exo::hil::canopen {
namespace {

constexpr std::int64_t kNsPer100Us = 100'000;

}  // namespace

EmcyProducer::EmcyProducer(ObjectDictionary& od, std::uint8_t node_id, FrameSink& sink)
    : od_(od), node_id_(node_id), sink_(sink) {
  using detail::RequireEntryType;
  RequireEntryType(od_, idx::kErrorRegister, 0, DataType::kUnsigned8, true);
  RequireEntryType(od_, idx::kCobIdEmcy, 0, DataType::kUnsigned32, false);
  RequireEntryType(od_, idx::kEmcyInhibitTime, 0, DataType::kUnsigned16, false);
  RequireEntryType(od_, idx::kDeviceErrorCode, 0, DataType::kUnsigned16, false);
  if (od_.FindObject(idx::kErrorHistory) != nullptr) {
    RequireEntryType(od_, idx::kErrorHistory, 0, DataType::kUnsigned8, true);
    while (history_capacity_ < 0xFE &&
           od_.Find(idx::kErrorHistory, static_cast<std::uint8_t>(history_capacity_ + 1)) !=
               nullptr) {
      RequireEntryType(od_, idx::kErrorHistory, static_cast<std::uint8_t>(history_capacity_ + 1),
                       DataType::kUnsigned32, true);
      ++history_capacity_;
    }
  }
  error_register_ = od_.Ref<std::uint8_t>(idx::kErrorRegister, 0);
  if (od_.Find(idx::kDeviceErrorCode, 0) != nullptr) {
    device_error_code_ = od_.Ref<std::uint16_t>(idx::kDeviceErrorCode, 0);
  }
}

void EmcyProducer::Reload() noexcept {
  const std::uint32_t cob = od_.Get<std::uint32_t>(idx::kCobIdEmcy, 0).value_or(EmcyId(node_id_));
  valid_ = (cob & kCobIdInvalid) == 0;
  cob_id_ = cob & kCobIdMask11;
  inhibit_ns_ =
      static_cast<std::int64_t>(od_.Get<std::uint16_t>(idx::kEmcyInhibitTime, 0).value_or(0)) *
      kNsPer100Us;
}

SdoAbortCode EmcyProducer::ValidateWrite(std::uint16_t index, std::uint8_t sub,
                                         std::uint32_t value) const noexcept {
  if (index == idx::kErrorHistory && sub == 0) {
    return value == 0 ? SdoAbortCode::kNone : SdoAbortCode::kValueRangeExceeded;
  }
  if (index == idx::kCobIdEmcy) {
    if (!Is11BitCobIdEntry(value)) return SdoAbortCode::kValueRangeExceeded;
    const bool valid = (value & kCobIdInvalid) == 0;
    return valid && IsRestrictedCobId(value & kCobIdMask11) ? SdoAbortCode::kValueRangeExceeded
                                                            : SdoAbortCode::kNone;
  }
  return SdoAbortCode::kNone;
}

void EmcyProducer::Written(std::uint16_t index, std::uint8_t sub) noexcept {
  if (index == idx::kCobIdEmcy || index == idx::kEmcyInhibitTime) {
    Reload();
  } else if (index == idx::kErrorHistory && sub == 0) {
    for (unsigned s = 1; s <= history_capacity_; ++s) {
      od_.Set<std::uint32_t>(idx::kErrorHistory, static_cast<std::uint8_t>(s), 0);
    }
  }
}

std::uint8_t EmcyProducer::ErrorRegister() const noexcept { return od_.Get(error_register_); }

SendStatus EmcyProducer::Signal(std::uint16_t code, std::uint8_t register_bits,
                                std::span<const std::uint8_t> manufacturer, bool may_send,
                                std::int64_t now_ns) noexcept {
  const auto reg = static_cast<std::uint8_t>(od_.Get(error_register_) | register_bits |
                                             error_register::kGeneric);
  od_.Set(error_register_, reg);
  if (device_error_code_) od_.Set(*device_error_code_, code);
  if (history_capacity_ > 0) {
    const std::uint8_t count =
        std::min(od_.Get<std::uint8_t>(idx::kErrorHistory, 0).value_or(0), history_capacity_);
    for (unsigned k = std::min<unsigned>(count, history_capacity_ - 1U); k >= 1; --k) {
      od_.Set<std::uint32_t>(
          idx::kErrorHistory, static_cast<std::uint8_t>(k + 1),
          od_.Get<std::uint32_t>(idx::kErrorHistory, static_cast<std::uint8_t>(k)).value_or(0));
    }
    od_.Set<std::uint32_t>(idx::kErrorHistory, 1, code);
    od_.Set<std::uint8_t>(
        idx::kErrorHistory, 0,
        static_cast<std::uint8_t>(std::min<unsigned>(count + 1U, history_capacity_)));
  }
  EmcyMessage m;
  m.code = code;
  m.error_register = reg;
  std::copy_n(manufacturer.begin(), std::min<std::size_t>(manufacturer.size(), 5),
              m.manufacturer.begin());
  return Queue(m, may_send, now_ns);
}

SendStatus EmcyProducer::Clear(std::uint8_t register_bits, bool may_send,
                               std::int64_t now_ns) noexcept {
  const std::uint8_t reg = od_.Get(error_register_);
  auto next = static_cast<std::uint8_t>(reg & ~register_bits);
  if ((next & ~error_register::kGeneric) == 0) next = 0;
  od_.Set(error_register_, next);
  if (reg == 0 || next != 0) return SendStatus::kOk;
  if (device_error_code_) od_.Set(*device_error_code_, std::uint16_t{0});
  return Queue(EmcyMessage{emcy::kErrorReset, 0, {}}, may_send, now_ns);
}

SendStatus EmcyProducer::Queue(const EmcyMessage& m, bool may_send, std::int64_t now_ns) noexcept {
  if (!may_send || !valid_ || count_ == queue_.size()) {
    ++stats_.dropped;
    return SendStatus::kBufferFull;
  }
  queue_[(head_ + count_) % queue_.size()] = m;
  ++count_;
  return Poll(now_ns);
}

SendStatus EmcyProducer::Poll(std::int64_t now_ns) noexcept {
  SendStatus status = SendStatus::kOk;
  while (count_ > 0 && (!sent_once_ || now_ns - last_sent_ns_ >= inhibit_ns_)) {
    const EmcyMessage& m = queue_[head_];
    head_ = (head_ + 1) % queue_.size();
    --count_;
    ++stats_.sent;
    status = sink_.Send(EmcyFrame(cob_id_, m));
    sent_once_ = true;
    last_sent_ns_ = now_ns;
  }
  return status;
}

void EmcyProducer::DropQueued() noexcept {
  stats_.dropped += count_;
  count_ = 0;
}

void EmcyProducer::Reset() noexcept {
  count_ = 0;
  sent_once_ = false;
}

}  // namespace exo::hil::canopen
