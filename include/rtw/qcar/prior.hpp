// The profile's prior for the model-based twin: a spatial spectrum, the German family plus a
// first-order roughness term, seen in time through the speed, times the band's high-pass.
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>

namespace rtw::qcar {

// One-sided spatial spectrum in W (rad/m), m^2 / (rad/m):
//   S(W) = a_v w_c^2 / ((W^2 + w_r^2)(W^2 + w_c^2)) + a_r / (W^2 + w_b^2)
// The first term is the German track spectrum (rtw-synth's irregularity), the second a
// first-order (1/W^2) term for the short-wavelength roughness and defects it leaves out.
struct ProfilePrior {
  double a_v = 4.032e-7;  // m rad (German low disturbance)
  double w_c = 0.8246;    // rad/m
  double w_r = 0.0206;    // rad/m
  double a_r = 0;         // m^2 rad/m: the roughness term's level
  double w_b = 1;         // rad/m: its corner
  // The band the estimate is wanted in (the pre-processing's zero-phase 2nd-order Butterworth
  // high-pass, |HP|^4 in power): the prior is of the profile in that band. 0: none.
  double band_low = 1;  // Hz
};

// The prior's one-sided density in time, m^2/Hz, at frequency f (Hz) and speed v (m/s):
// 2 pi / v * S(2 pi f / v) * |HP(f)|^4.
double prior_density(const ProfilePrior& p, double f, double speed);
// The prior's variance of the profile at speed v (m^2): prior_density integrated over f, that is
// the integral of S(W) |HP(v W / 2 pi)|^4 over W (quadrature on a log grid, 1e-4 relative).
double prior_variance(const ProfilePrior& p, double speed);

// The ABA the discrete support causes: the wheel passes a sleeper every `spacing` m, and the
// support's stiffness varies over each bay, so the ABA has a narrow-band part at the passing
// frequency v / spacing and its harmonics that no profile causes. Each harmonic is a resonator
// (relative bandwidth 2 `damping`, rms `level` m/s^2) added to the recorded ABA; level 0: none.
struct SupportModel {
  double spacing = 0.6;   // m
  double level = 0;       // m/s^2 rms per harmonic
  double damping = 0.02;  // the resonators' damping ratio
  int harmonics = 2;
};
// The support's one-sided ABA density at f (Hz) and speed v (m/s), (m/s^2)^2/Hz: per harmonic h
// (w_h = 2 pi h v / spacing, q = 4 zeta w_h level^2) the rate of the resonator,
// 2 q w^2 / ((w_h^2 - w^2)^2 + (2 zeta w_h w)^2) at w = 2 pi f; each integrates to level^2.
double support_density(const SupportModel& s, double f, double speed);

// The stochastic half of the model-based twin: the profile's prior and the ABA's white noise.
struct Stochastics {
  ProfilePrior profile;
  SupportModel support;
  // One-sided white measurement noise density of the recorded ABA, (m/s^2)^2/Hz. The default is
  // an IEPE acquisition's 2.55 uV/sqrt(Hz) on a 10 mV/g sensor (rtw-synth(1)).
  double noise_density = 6.25e-6;
};
// The prior file (rtw-prior(5)): `key: value` lines, keys a_v w_c w_r a_r w_b band_low
// support_spacing support_level support_damping support_harmonics noise_density, each optional (its
// default otherwise). Unknown or repeated keys, malformed, negative values, w_c, w_r, w_b or
// noise_density zero are DataErrors naming `source` and the line.
Stochastics parse_prior(std::string_view text, const std::string& source);
Stochastics read_prior(const std::string& path);
std::string format_prior(const Stochastics& s);

}  // namespace rtw::qcar
