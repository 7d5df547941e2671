// The position error of a journey as a smooth function of distance (rtw-align's drift mode):
// local shifts from windowed, normalised cross-correlation of the double-integrated ABA with the
// reference, and a robust, regularised piecewise-linear curve through them (Ceres). It extends
// the paper's single shift (section 3.2) to the GNSS drift and odometer scale error of a real
// journey; rtw::align::align (align/align.hpp) runs it after the rigid shift.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace rtw::align {

struct DriftOptions {
  double window = 6;          // m: length of each correlation window
  double hop = 1;             // m: distance between window starts
  double search = 1;          // m: largest local shift searched about the rigid shift (first pass)
  double refine = 0.1;        // m: searched about the curve in the later passes
  double knots = 2;           // m: knot spacing of the piecewise-linear curve
  double curvature = 0;       // 1/m: curvature scale the smoothness penalty allows; 0: by GCV
  double min_peak = 0.3;      // windows whose correlation peak is lower are rejected
  double tolerance = 0.01;    // m: windows further from the curve (and 4 robust sigma) are rejected
  double min_accepted = 0.5;  // fraction of accepted windows below which the drift is unresolved
  int passes = 3;             // estimate, warp the reference by the curve, estimate again
};

struct DriftWindow {
  double distance = 0;    // m: centre of the window (reported position)
  double shift = 0;       // m: local shift, reported position minus reference position
  double peak = 0;        // normalised correlation at the peak
  double confidence = 0;  // peak over the highest other peak (see Shift)
  double fitted = 0;      // m: the fitted curve at `distance`
  bool accepted = false;
  std::string reason;  // why rejected: "low peak", "low confidence", "at limit", "inconsistent"
};

// Piecewise linear through values at start + k spacing; constant beyond both ends.
struct DriftCurve {
  double start = 0, spacing = 1;
  std::vector<double> values;
  double operator()(double x) const;
};

struct DriftResult {
  std::vector<DriftWindow> windows;
  DriftCurve curve;
  bool resolved = false;
  std::string reason;  // why unresolved
  int rejected = 0;
  double residual_rms = 0;  // m: accepted windows about the curve
  double curvature = 0;     // 1/m: the smoothness used (given, or chosen by GCV)
};

// The drift of signals (grid x0 + j h, reported positions) against references (grid ref0 + i h)
// that share one position error, starting from the rigid shift. Throws UsageError for options
// out of range; an unresolvable drift is `resolved = false` with the reason, never an exception.
DriftResult estimate_drift(const std::vector<Eigen::VectorXd>& signals, double x0,
                           const std::vector<Eigen::VectorXd>& references, double ref0, double h,
                           double rigid_shift, const DriftOptions& o);

// UsageError naming the option when a value lies outside its documented range.
void validate(const DriftOptions& o);

// The vehicle's phase delay tau(f) = -arg H(f) / (2 pi f) (s) of its response H from the rail
// under the axle to the axle box, at increasing frequencies (Hz): linear between them, held
// beyond both ends. It depends on frequency (the sprung mass, the wheel on the track), so one
// constant delay cannot serve every speed; data/calibrate_delay.py measures it.
struct PhaseDelay {
  std::vector<double> frequency, delay;
  bool empty() const { return frequency.empty(); }
  double operator()(double f) const;
};

// "F:S,F:S,..." (Hz, s; frequencies increasing, delays within [-1, 1] s). Throws UsageError.
PhaseDelay parse_phase_delay(const std::string& text);

// x (a time signal at `rate`) with each frequency f moved earlier by tau(f): the all-pass
// exp(+i 2 pi f tau(f)) applied by a zero-padded DFT, which undoes the vehicle's phase lag.
Eigen::VectorXd advance(const Eigen::VectorXd& x, double rate, const PhaseDelay& tau);

// x (a space signal at `rate` samples per metre) without the lines of sleeper passing: the
// wavenumbers k / spacing (k = 1, 2, ...) up to k_max, each removed by a smooth notch of
// +-kSleeperNotch relative width (room for a position scale error and drift). The loaded
// wheel dips between sleepers by the support's stiffness variation, a pattern fixed to the
// track that the trolley does not see; left in, it biases the correlation by millimetres.
inline constexpr double kSleeperNotch = 0.05;
Eigen::VectorXd remove_sleeper_lines(const Eigen::VectorXd& x, double rate, double spacing,
                                     double k_max);

}  // namespace rtw::align
