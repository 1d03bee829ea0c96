#pragma once
/// @file
/// The human arm, generated per subject from config/subjects.yaml: a right arm with 9 revolute
/// joints, written as URDF text so the simulator and the controller's model library load it like
/// any other URDF.
///
/// Joints, in chain order (all through the same zero pose as urdf/exoskeleton.urdf: arm hanging,
/// elbow extended, forearm neutral with the thumb forward, palm towards the body):
///   sc_elevation (+: elevation), sc_protraction (+: protraction)   sternoclavicular
///   shoulder_flexion, shoulder_abduction, shoulder_rotation (+: internal)   glenohumeral
///   elbow_flexion, forearm_pronation (+: pronation), wrist_flexion, wrist_deviation (+: ulnar)
/// World = thorax frame at the right sternoclavicular joint: x anterior, y left, z up.
///
/// Segment parameters: upper arm and forearm lengths from the subject (the paper's volunteer
/// table); hand length scaled from de Leva's mean by stature; masses, centres of mass and radii
/// of gyration from de Leva (1996), Table 4 (adjusted Zatsiorsky-Seluyanov), by sex. Links that
/// only separate coincident joint axes carry a small configurable regularising mass.
///
/// Loading is configuration (throws std::runtime_error naming file and key); generation is pure.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace exo::model {

/// Sex, selecting the de Leva column.
enum class Sex { kMale, kFemale };

/// One subject of config/subjects.yaml.
struct Subject {
  int id = 0;         ///< number used on the command line (--subject N)
  std::string label;  ///< free text, e.g. "volunteer #1 (seed paper)"
  Sex sex = Sex::kMale;
  double height = 0.0;             ///< stature [m]
  double mass = 0.0;               ///< body mass [kg]
  double upper_arm = 0.0;          ///< shoulder to elbow joint centre [m]
  double forearm = 0.0;            ///< elbow to wrist joint centre [m]
  std::optional<double> hand;      ///< wrist joint centre to MET3 [m]; default: scaled de Leva
  std::optional<double> clavicle;  ///< SC joint to glenohumeral centre [m]; default: per height
  /// The subject's strength as a fraction of ArmModelSettings::max_torque [-], in [0.2, 2]: the
  /// generated arm's effort limits (the human motor model's saturation, the muscle model's
  /// maximum torque) are max_torque x strength. Default 1.
  double strength = 1.0;
};

/// Generation settings shared by all subjects (the `model` section of subjects.yaml).
struct ArmModelSettings {
  double clavicle_per_height = 0.095;  ///< SC-to-GH distance / stature [-]
  /// Direction of the SC-to-GH segment in the thorax frame (normalised on use).
  Eigen::Vector3d clavicle_direction = Eigen::Vector3d(-0.18, -0.97, 0.16);
  double virtual_link_mass = 0.05;      ///< mass of each axis-separating link [kg]
  double virtual_link_gyration = 0.02;  ///< its radius of gyration, all axes [m]
  double max_velocity = 20.0;           ///< URDF velocity limit of every joint [rad/s]
  /// URDF effort limit per joint in chain order (bounds for the human motor model) [N m].
  std::vector<double> max_torque = {40, 40, 70, 60, 40, 70, 10, 12, 10};
};

/// Contents of config/subjects.yaml.
struct SubjectsFile {
  std::string source;             ///< the file
  ArmModelSettings settings;      ///< `model` section (defaults when absent)
  std::vector<Subject> subjects;  ///< `subjects` list, in file order
};

/// Inertial parameters of one segment, in its link frame (origin at the proximal joint, z along
/// the segment towards proximal, x anterior and y medial in the zero pose).
struct SegmentInertia {
  double length = 0.0;                                ///< [m]
  double mass = 0.0;                                  ///< [kg]
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      ///< centre of mass [m]
  Eigen::Vector3d inertia = Eigen::Vector3d::Zero();  ///< principal moments about the COM [kg m^2]
};

/// The subject's arm segments (de Leva 1996 Table 4 applied to the subject).
struct ArmSegments {
  double clavicle = 0.0;  ///< SC-to-GH distance [m]
  SegmentInertia upper_arm;
  SegmentInertia forearm;
  SegmentInertia hand;
};

/// Reads config/subjects.yaml.
/// @throws std::runtime_error naming the file and the key (e.g. "subjects[2].mass") and the
///         expected value; duplicate subject ids are an error
SubjectsFile LoadSubjects(const std::string& path);

/// The subject with `id`.
/// @throws std::runtime_error listing the ids in the file when there is none
const Subject& FindSubject(const SubjectsFile& file, int id);

/// Segment lengths, masses, centres of mass and inertias of `subject`.
ArmSegments ComputeArmSegments(const Subject& subject, const ArmModelSettings& settings);

/// URDF text of the subject's right arm (robot name "human_arm_subject<id>"). Deterministic:
/// the same inputs give byte-identical text.
std::string GenerateArmUrdf(const Subject& subject, const ArmModelSettings& settings);

}  // namespace exo::model
