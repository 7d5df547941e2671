// The dsp operations as stages (rtw/stage/stage.hpp), each with its options struct that
// registers itself on a parser, so that a default is written once: rtw-filter, rtw-integrate
// and rtw-resample are these plus option handling.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "rtw/dsp/domain.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/dsp/integrate.hpp"
#include "rtw/dsp/resample.hpp"
#include "rtw/stage/stage.hpp"
#include "rtw/trust/trust.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw::dsp {

// rtw-filter: Butterworth low/high/band-pass/band-stop, zero-phase or causal, on the chosen
// channels (in place; the others pass through).
struct FilterOptions {
  std::string band;             // lowpass, highpass, bandpass, bandstop
  std::vector<double> cutoffs;  // Hz, or cycles per metre in the space domain
  int order = 2;                // scipy.signal.butter's N
  bool causal = false;          // sosfilt instead of sosfiltfilt
  std::string pad = "odd";      // zero-phase edge extension
  int padlen = -1;              // -1: SciPy's default
  int threads = 0;              // 0: one per core
  bool allow_short = false;     // no record-length rule (min_record_frames), as SciPy
  std::vector<std::string> channels;
  void register_on(cli::Parser& p);
  void validate() const;  // UsageError
};
std::unique_ptr<stage::Stage> filter_stage(const FilterOptions& o);

// rtw-integrate: integration with drift suppression; the result is a derived channel. The
// program's default is the spectral integrator (exact over the band, drift high-pass far below
// it); --method trapezoid gives the trapezoidal rule with its 1 Hz high-pass.
struct IntegrateStageOptions {
  IntegrateOptions integrate{.method = IntegrationMethod::spectral};
  bool differentiate = false;  // the central difference instead (dsp::CentralDifference)
  bool allow_short = false;    // no record-length rule for the drift high-pass
  // The sensor to deconvolve (spectral only): a rtw-sensor(5) file (--sensor) or corners from a
  // datasheet (--sensor-highpass, repeatable); read into integrate.sensor by integrate_stage.
  std::string sensor_file;
  std::vector<double> sensor_highpass;
  int threads = 0;
  std::vector<std::string> channels;
  stage::OutputChannels output;
  trust::TrustOptions trust;  // NAME_valid, NAME_sd (rtw/trust/trust.hpp)
  void register_on(cli::Parser& p);
  void validate() const;
};
// The name of the channel derived from `name` by integrating `times` times: NAME_velocity
// (once) or NAME_displacement (twice), what integrating an acceleration gives.
std::string integrated_name(const std::string& name, int times);
// With --differentiate: NAME_derivative (once) or NAME_derivative2 (twice).
std::string differentiated_name(const std::string& name, int times);
// The stage with the trust companions of each derived channel; the extent is the measured
// impulse response's (trust::energy_extent). With a sensor, the header key `integrate_sensor`
// records the response deconvolved (DataError naming the file if --sensor cannot be read).
std::unique_ptr<stage::Stage> integrate_stage(const IntegrateStageOptions& o);
// The kernel of integrate_stage for a stream and a number of channels.
std::unique_ptr<stage::Kernel> integrate_kernel(const IntegrateStageOptions& o, const Header& in,
                                                int channels);

// rtw-resample --rate: every channel to a new sample rate (resample_poly).
// rtw-resample --rate. The position channel (`position`, or the one named by --position, which
// DomainOptions registers) is interpolated, not filtered: LinearRateResampler.
struct RateOptions {
  double rate = 0;
  std::string position;  // empty: the channel named position, if there is one
  ResampleOptions fir;
  int threads = 0;
  void register_on(cli::Parser& p);
  void validate() const;
};
std::unique_ptr<stage::Stage> rate_stage(const RateOptions& o);

// rtw-resample --to-space / --to-time: the mapping between time and distance along the track.
struct DomainOptions {
  std::string position;  // the position channel (m)
  std::string interp = "linear";
  ToSpaceOptions to_space;  // spacing, drop_reversals
  std::string reference;    // --to-time: the time-domain stream whose positions are sampled
  std::string fill;         // --to-time: value outside the space stream (empty: an error)
  void register_on(cli::Parser& p);
};
std::unique_ptr<stage::Stage> to_space_stage(const DomainOptions& o);
// Reads the reference stream (its position channel) when the stage starts.
std::unique_ptr<stage::Stage> to_time_stage(const DomainOptions& o);

}  // namespace rtw::dsp
