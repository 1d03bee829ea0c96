#pragma once
/// @file
/// The error every configuration loader throws (exo/support/yaml_reader.hpp).

#include <stdexcept>

namespace exo::support {

/// A configuration file that cannot be read or that holds a bad value; what() is
/// "FILE:LINE: KEY: what was expected" (the shape of exo/support/yaml_reader.hpp), or, for a
/// value checked after loading, "KEY: VALUE: expected ...".
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace exo::support
