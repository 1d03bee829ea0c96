#include "exo/model/exoskeleton_fit.hpp"

#include <algorithm>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace exo::model {

ExoskeletonFit FitExoskeleton(const ExoskeletonConfig& base, const Subject& subject,
                              const ArmModelSettings& settings) {
  const ArmSegments arm = ComputeArmSegments(subject, settings);
  ExoskeletonFit fit;
  fit.config = base;
  for (SegmentLength& s : fit.config.segments) {
    FittedSegment f;
    f.name = s.name;
    if (s.name == "shoulder_width") {
      f.wanted = arm.clavicle;
    } else if (s.name == "upper_arm") {
      f.wanted = arm.upper_arm.length;
    } else if (s.name == "forearm") {
      f.wanted = arm.forearm.length;
    } else {
      throw std::runtime_error(base.source + ": segment_lengths." + s.name +
                               ": no human segment to fit it to (the fit knows shoulder_width, "
                               "upper_arm, forearm)");
    }
    f.length = std::clamp(f.wanted, s.min, s.max);
    f.clamped = f.length != f.wanted;
    s.length = f.length;
    fit.segments.push_back(f);
  }
  return fit;
}

std::string WriteExoskeletonConfig(const ExoskeletonFit& fit, const std::string& urdf,
                                   const std::string& origin) {
  std::ostringstream out;
  out << std::setprecision(6);
  out << "# The exoskeleton fitted to " << origin << ".\n"
      << "# Written by exo-fit-exoskeleton (docs/models.md \"Per-subject fit\"): every adjustable\n"
      << "# segment set to the subject's segment length, clamped to the tube's stroke.\n"
      << "# Generated: edit the subject, not this file.\n"
      << "urdf: " << urdf << "\n"
      << "segment_lengths:\n";
  for (std::size_t i = 0; i < fit.config.segments.size(); ++i) {
    const SegmentLength& s = fit.config.segments[i];
    const FittedSegment& f = fit.segments[i];
    out << "  " << s.name << ":";
    if (f.clamped) out << "  # wanted " << f.wanted << " m: outside the stroke, clamped";
    out << "\n"
        << "    joint: " << s.joint << "\n"
        << "    length: " << s.length << "\n"
        << "    min: " << s.min << "\n"
        << "    max: " << s.max << "\n";
  }
  return out.str();
}

}  // namespace exo::model
