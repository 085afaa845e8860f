#include "cli/experiment/learning_speed.h"

namespace cimarl::experiment {

LearningSpeed learning_speed(const std::vector<CurvePoint>& curve, double level) {
  LearningSpeed s;
  if (curve.empty()) return s;
  s.has_curve = true;
  s.episodes_to_level = curve.back().episode;
  for (const CurvePoint& p : curve) {
    if (p.value >= level) {
      s.reached = true;
      s.episodes_to_level = p.episode;
      break;
    }
  }
  const double span = static_cast<double>(curve.back().episode - curve.front().episode);
  if (span <= 0) {
    s.normalised_auc = curve.front().value;
    return s;
  }
  double area = 0;
  for (size_t i = 1; i < curve.size(); ++i) {
    area += 0.5 * (curve[i].value + curve[i - 1].value) *
            static_cast<double>(curve[i].episode - curve[i - 1].episode);
  }
  s.normalised_auc = area / span;
  return s;
}

std::vector<CurvePoint> on_logging_grid(const std::vector<CurvePoint>& curve, int64_t period) {
  if (period <= 1) return curve;
  std::vector<CurvePoint> out;
  out.reserve(curve.size());
  for (const CurvePoint& p : curve) {
    const int64_t x = p.episode / period * period;
    if (out.empty() || out.back().episode != x) out.push_back({x, p.value});
  }
  return out;
}

}  // namespace cimarl::experiment
