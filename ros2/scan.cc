#include "ros2/scan.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace cimarl::ros2 {
namespace {

constexpr double kTwoPi = 6.283185307179586;

std::string value(double v) { return std::to_string(v); }

}  // namespace

void ScanView::validate() const {
  if (count == 0 || ranges == nullptr) throw std::invalid_argument("scan: ranges is empty");
  if (!std::isfinite(angle_increment) || angle_increment == 0.0f) {
    throw std::invalid_argument("scan: angle_increment = " + value(angle_increment) +
                                ": must be finite and non-zero");
  }
  if (!std::isfinite(angle_min)) {
    throw std::invalid_argument("scan: angle_min = " + value(angle_min) + ": must be finite");
  }
  if (!(range_max > range_min) || !std::isfinite(range_max) || !std::isfinite(range_min)) {
    throw std::invalid_argument("scan: range_min = " + value(range_min) + ", range_max = " +
                                value(range_max) + ": range_max must be above range_min");
  }
}

ResampledScan resample_scan(const ScanView& scan, const tb3::NavParams& params) {
  scan.validate();
  ResampledScan out;
  const double inc = scan.angle_increment;
  // Increments in a full turn (need not be an integer).
  const double period = kTwoPi / std::fabs(inc);
  for (int k = 0; k < tb3::kBeams; ++k) {
    const double angle = kTwoPi * k / tb3::kBeams;
    // Position of the beam's angle in units of the scan's increment from angle_min, in
    // [0, period).
    double t = std::fmod((angle - scan.angle_min) / inc, period);
    if (t < 0) t += period;
    long index = std::lround(t);
    if (index > static_cast<long>(scan.count) - 1) {
      // Past the last reading: the first one (from the other side of the turn) if near.
      index = period - t <= 0.5 ? 0 : -1;
    }
    float r;
    if (index < 0) {
      r = static_cast<float>(params.range_max);
      ++out.uncovered;
    } else {
      const float raw = scan.ranges[index];
      if (raw == -std::numeric_limits<float>::infinity()) {
        r = static_cast<float>(params.range_min);
        ++out.invalid;
      } else if (std::isnan(raw) || raw > scan.range_max || raw < scan.range_min) {  // +inf too
        r = static_cast<float>(params.range_max);
        ++out.invalid;
      } else {
        r = static_cast<float>(
            std::clamp(static_cast<double>(raw), params.range_min, params.range_max));
      }
    }
    out.ranges[k] = r;
  }
  out.min_range = *std::min_element(out.ranges, out.ranges + tb3::kBeams);
  return out;
}

}  // namespace cimarl::ros2
