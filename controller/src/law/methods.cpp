#include "exo/controller/law/methods.hpp"

#include <algorithm>
#include <cmath>

#include "exo/controller/law/binding_alignment.hpp"
#include "exo/controller/law/coordination.hpp"
#include "exo/controller/law/feed_forward.hpp"
#include "exo/controller/law/force_classifier.hpp"
#include "exo/model/kinematics.hpp"

namespace exo::controller {
namespace {

/// Zeroes every field of `terms` (the methods then fill what they use).
void Clear(ControlTerms& terms) noexcept {
  terms.tau_cmd.setZero();
  terms.tau_com.setZero();
  terms.tau_friction.setZero();
  terms.tau_gravity.setZero();
  terms.tau_ft.setZero();
  terms.tau_bas.setZero();
  terms.tau_fcm.setZero();
  for (auto& cuff : terms.k_f) cuff = {0.0, 0.0};
  for (auto& cuff : terms.k_t) cuff = {0.0, 0.0};
  terms.k_c_elbow = 0.0;
  terms.k_c_wrist = 0.0;
  terms.intent_elbow = 0;
  terms.intent_wrist = 0;
  terms.tau_inertia.setZero();
  terms.tau_coriolis.setZero();
  terms.p_c_elbow = 0.0;
  terms.p_c_wrist = 0.0;
  terms.tau_human.setZero();
  terms.tau_breakaway.setZero();
  terms.tau_net.setZero();
}

/// What every method shares: the model workspace and tau_com.
class LawBase : public ControlLaw {
 public:
  LawBase(Method method, const ControlLawConfig& config, const model::Model<kJoints>& model)
      : method_(method), model_(&model), feedforward_(model, config.feedforward) {}

  [[nodiscard]] Method method() const noexcept override { return method_; }

 protected:
  /// Clears `terms`, runs the feed-forward (and with it the kinematics of input.q).
  void FeedForward(const ControlInput& input, ControlTerms& terms) noexcept {
    Clear(terms);
    feedforward_.Compute(input, data_, ff_, terms.tau_human);
    CopyFeedForward(terms);
  }
  /// The same with a per-joint inertia scale in place of s_M (VMC's rho).
  void FeedForward(const ControlInput& input, ControlTerms& terms,
                   const JointVector& inertia_scale) noexcept {
    Clear(terms);
    feedforward_.Compute(input, data_, ff_, terms.tau_human, inertia_scale);
    CopyFeedForward(terms);
  }
  void CopyFeedForward(ControlTerms& terms) const noexcept {
    terms.tau_com = ff_.total;
    terms.tau_breakaway = ff_.breakaway;
    terms.tau_net = ff_.net;
    terms.tau_inertia = ff_.inertia;
    terms.tau_coriolis = ff_.coriolis;
    terms.tau_gravity = ff_.gravity;
    terms.tau_friction = ff_.friction;
  }
  /// tau_cmd = tau_com + tau_ft.
  static void Finish(ControlTerms& terms) noexcept { terms.tau_cmd = terms.tau_com + terms.tau_ft; }

  Method method_;
  const model::Model<kJoints>* model_;
  DynamicsFeedForward feedforward_;
  model::Data<kJoints> data_;
  FeedForwardTerms ff_;
};

/// "ff": feed-forward + decoupled J^T F at each cuff (the paper's "traditional decoupling
/// method": SC1..SH2 from UA only, EL1..EL2 from FA only, WR1..WR3 from HA only).
class DecoupledLaw final : public LawBase {
 public:
  DecoupledLaw(const ControlLawConfig& config, const model::Model<kJoints>& model)
      : LawBase(Method::kFeedForward, config, model), gain_(config.ff.gain) {
    frame_ = {model.FrameIndex("ft_ua"), model.FrameIndex("ft_fa"), model.FrameIndex("ft_ha")};
    range_ = {model.Range("SC1", "SH2"), model.Range("EL1", "EL2"), model.Range("WR1", "WR3")};
  }
  void Reset(const ControlInput& /*input*/) noexcept override {}
  void Compute(const ControlInput& input, ControlTerms& terms) noexcept override {
    FeedForward(input, terms);
    JointVector raw = JointVector::Zero();
    for (std::size_t c = 0; c < kCuffs; ++c) {
      const model::JointRange r = range_[c];
      Eigen::Matrix<double, 6, 4> j = Eigen::Matrix<double, 6, 4>::Zero();
      FrameJacobian(*model_, data_, frame_[c], r, model::ReferenceFrame::kLocal,
                    j.leftCols(r.count));
      raw.segment(r.first, r.count).noalias() = j.leftCols(r.count).transpose() * input.wrench[c];
    }
    terms.tau_ft = gain_.cwiseProduct(raw);
    Finish(terms);
  }

 private:
  JointVector gain_;
  std::array<int, kCuffs> frame_{};
  std::array<model::JointRange, kCuffs> range_{};
};

/// "vmc": virtual mass control as the paper's reference has it (zimmermann2020iros, ANYexo):
/// the measured acceleration fed through the inverse dynamics, tau = rho .* (M qdd_hat) + h + g
/// + f, so that the person moves an exoskeleton of apparent inertia (1 - rho) M. The ANYexo
/// measures qdd with IMUs; this exoskeleton has none on the bus, so qdd_hat is the
/// wrench-balance estimate (acceleration_estimate.hpp; M qdd_hat = tau_net). No other force
/// feedback: the person's wrench enters through tau_net (docs/control-law.md "VMC").
class VirtualMassLaw final : public LawBase {
 public:
  VirtualMassLaw(const ControlLawConfig& config, const model::Model<kJoints>& model)
      : LawBase(Method::kVirtualMass, config, model),
        inertia_reduction_(config.vmc.inertia_reduction) {}
  void Reset(const ControlInput& /*input*/) noexcept override {}
  void Compute(const ControlInput& input, ControlTerms& terms) noexcept override {
    FeedForward(input, terms, inertia_reduction_);
    Finish(terms);
  }

 private:
  JointVector inertia_reduction_;
};

/// BAS's configuration for `method`: bas+fcm runs it with its own gain (bas_fcm.bas_gain).
BasConfig BasFor(Method method, const ControlLawConfig& config) {
  BasConfig bas = config.bas;
  if (method == Method::kBasFcm) bas.gain = config.bas_fcm.bas_gain;
  return bas;
}

/// FCM's configuration for `method`: bas+fcm runs it with its own gain (bas_fcm.fcm_gain).
FcmConfig FcmFor(Method method, const ControlLawConfig& config) {
  FcmConfig fcm = config.fcm;
  if (method == Method::kBasFcm) fcm.gain = config.bas_fcm.fcm_gain;
  return fcm;
}

/// "bas", "fcm", "bas+fcm": classification, then Strategy 1 and/or Strategy 2.
class InteractionLaw final : public LawBase {
 public:
  InteractionLaw(Method method, const ControlLawConfig& config, const model::Model<kJoints>& model)
      : LawBase(method, config, model),
        classifier_(config.classifier.redundant_gain),
        bas_(model, BasFor(method, config)),
        fcm_(model, FcmFor(method, config)),
        use_bas_(method == Method::kBas || method == Method::kBasFcm),
        use_fcm_(method == Method::kFcm || method == Method::kBasFcm) {}
  void Reset(const ControlInput& /*input*/) noexcept override {}
  void Compute(const ControlInput& input, ControlTerms& terms) noexcept override {
    FeedForward(input, terms);
    classifier_.Classify(input.wrench, classified_);
    if (use_bas_) {
      bas_.Compute(data_, classified_, bas_result_);
      terms.tau_bas = bas_result_.tau;
      for (std::size_t c = 0; c < kCuffs; ++c) {
        for (std::size_t p = 0; p < 2; ++p) {
          terms.k_f[c][p] = bas_result_.gains[c][p].k_f;
          terms.k_t[c][p] = bas_result_.gains[c][p].k_t;
        }
      }
    }
    if (use_fcm_) {
      fcm_.Compute(data_, classified_, fcm_result_);
      terms.tau_fcm = fcm_result_.tau;
      terms.k_c_elbow = fcm_result_.elbow.k_c;
      terms.k_c_wrist = fcm_result_.wrist.k_c;
      terms.p_c_elbow = fcm_result_.elbow.p;
      terms.p_c_wrist = fcm_result_.wrist.p;
      terms.intent_elbow = static_cast<std::uint8_t>(fcm_result_.elbow.intent);
      terms.intent_wrist = static_cast<std::uint8_t>(fcm_result_.wrist.intent);
    }
    terms.tau_ft = terms.tau_bas + terms.tau_fcm;  // eq. control_law3
    Finish(terms);
  }

 private:
  ForceClassifier classifier_;
  BindingAlignment bas_;
  CoordinationMechanism fcm_;
  bool use_bas_;
  bool use_fcm_;
  ClassifiedForces classified_;
  BasResult bas_result_;
  FcmResult fcm_result_;
};

}  // namespace

std::unique_ptr<ControlLaw> MakeControlLaw(Method method, const ControlLawConfig& config,
                                           const model::Model<kJoints>& model) {
  ValidateControlLawConfig(config);
  switch (method) {
    case Method::kFeedForward: return std::make_unique<DecoupledLaw>(config, model);
    case Method::kVirtualMass: return std::make_unique<VirtualMassLaw>(config, model);
    case Method::kBas:
    case Method::kFcm:
    case Method::kBasFcm: return std::make_unique<InteractionLaw>(method, config, model);
  }
  throw std::runtime_error(config.source + ": method " + std::to_string(static_cast<int>(method)) +
                           " is not a known method");
}

}  // namespace exo::controller
