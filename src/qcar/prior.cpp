// The profile prior's density in time (rtw/qcar/prior.hpp).
#include "rtw/qcar/prior.hpp"

#include <cmath>
#include <numbers>

namespace rtw::qcar {

double prior_density(const ProfilePrior& p, double f, double speed) {
  const double w = 2 * std::numbers::pi * f / speed, w2 = w * w;  // rad/m
  const double german = p.a_v * p.w_c * p.w_c / ((w2 + p.w_r * p.w_r) * (w2 + p.w_c * p.w_c));
  const double rough = p.a_r / (w2 + p.w_b * p.w_b);
  double band = 1;
  if (p.band_low > 0) {
    const double r4 = std::pow(f / p.band_low, 4);
    band = r4 / (1 + r4);  // |HP|^2 of the 2nd-order Butterworth; zero-phase squares it
    band *= band;
  }
  return 2 * std::numbers::pi / speed * (german + rough) * band;
}

}  // namespace rtw::qcar
