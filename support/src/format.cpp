#include "exo/support/format.hpp"

#include <array>
#include <charconv>

namespace exo::support {

std::string FormatNumber(double value) {
  // 32 characters hold the longest shortest-round-trip text of a double ("-2.2250738585072014e-308"
  // has 24).
  std::array<char, 32> text{};
  const std::to_chars_result r = std::to_chars(text.data(), text.data() + text.size(), value);
  return {text.data(), r.ptr};
}

}  // namespace exo::support
