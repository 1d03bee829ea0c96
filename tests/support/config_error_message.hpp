#pragma once
// What the support suite's tests compare: the message of the ConfigError a call throws.

#include <string>

#include "exo/support/config_error.hpp"

namespace exo::test {

/// The message of the ConfigError that `f` throws ("" when it throws none).
template <typename F>
std::string MessageOf(F&& f) {
  try {
    f();
  } catch (const support::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace exo::test
