#pragma once
// Private to hil/src: the configuration-time data type check that SlaveNode and its parts
// (EmcyProducer, PdoService) make on the communication objects they serve.

#include <cstdint>
#include <string>

#include "exo/hil/canopen/object_dictionary.hpp"
#include "exo/hil/canopen/types.hpp"
#include "exo/hil/hex_text.hpp"

namespace exo::hil::canopen::detail {

/// Throws OdError naming the entry and the expected type when entry (index, sub) exists with a
/// data type other than `type`, or is missing while `required`.
inline void RequireEntryType(const ObjectDictionary& od, std::uint16_t index, std::uint8_t sub,
                             DataType type, bool required) {
  const Entry* e = od.Find(index, sub);
  if (e == nullptr) {
    if (required) {
      throw OdError("SlaveNode: object dictionary entry " + EntryText(index, sub) +
                    " is missing; expected " + std::string(ToString(type)));
    }
    return;
  }
  if (e->type != type) {
    throw OdError("SlaveNode: object dictionary entry " + EntryText(index, sub) +
                  " has data type " + std::string(ToString(e->type)) + "; expected " +
                  std::string(ToString(type)));
  }
}

}  // namespace exo::hil::canopen::detail
