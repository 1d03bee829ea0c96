#pragma once
/// @file
/// Number formatting for messages (configuration errors, reports).

#include <string>

namespace exo::support {

/// The shortest decimal text that reads back as exactly `value` ("0.1", "2.5e-05", "250",
/// "-0", "inf", "nan"): a message shows the number the user wrote, not a rounded one.
std::string FormatNumber(double value);

}  // namespace exo::support
