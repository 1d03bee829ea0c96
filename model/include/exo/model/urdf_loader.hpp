#pragma once
/// @file
/// Reading a URDF into urdfdom's description and checking it is fit for dynamics.
///
/// Everything here is configuration: it throws std::runtime_error whose message names the
/// source (file name or the label given for a string), the URDF element at fault and what was
/// expected. Nothing here is meant for a real-time path.
///
/// urdfdom's own errors (a joint naming a parent link that does not exist, malformed XML, a
/// missing attribute) are captured from its console_bridge log while parsing and put into the
/// exception message, so they are not lost on a console nobody reads.

#include <urdf_model/model.h>

#include <memory>
#include <string>
#include <string_view>

namespace exo::model {

/// Parses URDF text with urdfdom and validates it (ValidateUrdf()).
/// @param[in] xml     the URDF document
/// @param[in] source  label used in error messages (e.g. the file it came from)
/// @returns the parsed model; never null
/// @throws std::runtime_error naming `source` and the element when parsing or validation fails
std::shared_ptr<urdf::ModelInterface> LoadUrdfString(const std::string& xml,
                                                     std::string_view source);

/// Reads the file at `path` and calls LoadUrdfString() with `path` as the source label.
/// @throws std::runtime_error when the file cannot be read, parsed or validated
std::shared_ptr<urdf::ModelInterface> LoadUrdfFile(const std::string& path);

/// Checks what urdfdom does not and dynamics needs:
/// - the joints form a tree: every link is the child of at most one joint and none is its own
///   ancestor (urdfdom accepts loops);
/// - joint types are revolute, continuous or fixed (the model has no prismatic, floating or
///   planar joints);
/// - movable joint axes are non-zero (they are normalised by the model builders);
/// - revolute joints have <limit> with lower <= upper, velocity > 0 and effort > 0;
/// - every <inertial> has mass > 0 [kg] and an inertia tensor [kg m^2] that is symmetric
///   positive definite and satisfies the triangle inequality of a rigid body
///   (I_xx + I_yy >= I_zz and permutations, on the principal moments);
/// - every movable joint's child link carries mass, itself or through links fixed to it, so
///   the mass matrix is positive definite.
/// @throws std::runtime_error naming `source`, the link or joint and the violated rule
void ValidateUrdf(const urdf::ModelInterface& model, std::string_view source);

}  // namespace exo::model
