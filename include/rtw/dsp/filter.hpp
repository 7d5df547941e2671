// Digital Butterworth filters as second-order sections, causal and zero-phase filtering.
//
// Everything here reproduces SciPy 1.10 (scipy.signal.butter(..., output='sos'), sosfilt,
// sosfilt_zi, sosfiltfilt) so that a user's SciPy script and the rtw command give the same
// numbers. The paper's pre-processing (section 3.2) band-passes the ABA forwards and backwards
// with a second-order Butterworth filter, 1 Hz to 1 000 Hz.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "rtw/stage/stage.hpp"

namespace rtw::dsp {

struct Recursion;  // the prepared recursion (filter.cpp)

namespace detail {
// Allocator for the block buffers (tens of MB): large ones on 2 MB boundaries and advised as
// transparent huge pages, so that first touching them costs ~1/500 of the page faults.
void* big_alloc(std::size_t bytes);
void big_free(void* p) noexcept;
template <class T>
struct BigAllocator {
  using value_type = T;
  BigAllocator() = default;
  template <class U>
  BigAllocator(const BigAllocator<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(big_alloc(n * sizeof(T))); }
  void deallocate(T* p, std::size_t) noexcept { big_free(p); }
  bool operator==(const BigAllocator&) const { return true; }
};
using BigVector = std::vector<double, BigAllocator<double>>;
}  // namespace detail

// Second-order sections, one row per section: b0 b1 b2 a0 a1 a2 (a0 = 1), as SciPy's `sos`.
using Sos = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;

enum class BandType { lowpass, highpass, bandpass, bandstop };
BandType parse_band_type(const std::string& name);  // "lowpass", "highpass", ... (UsageError)

// scipy.signal.butter(order, cutoffs, btype, fs=rate, output='sos'): the analog prototype,
// prewarped band edges, the bilinear transform and zpk2sos with 'nearest' pairing.
// `order` as in SciPy: a band-pass or band-stop of order N has 2N poles. cutoffs: one value
// (low/high-pass) or two (band-pass/stop), in Hz (or cycles per metre) with `rate` samples per
// second (per metre). Throws UsageError for order outside 1..20, cut-offs not inside
// (0, rate/2), LO >= HI or the wrong number of cut-offs.
Sos design_butterworth(int order, BandType type, const std::vector<double>& cutoffs, double rate);

// Initial state of every section for a unit step's steady state (scipy.signal.sosfilt_zi):
// row s = the two delay values of section s (transposed direct form II).
Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> sosfilt_zi(const Sos& sos);

// Causal filtering, as scipy.signal.sosfilt (transposed direct form II, same operation
// order). `state` (sections x 2) is used as the initial state and holds the final one.
void sosfilt_inplace(const Sos& sos, double* x, Eigen::Index n,
                     Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>& state);
// sosfilt with zero initial state.
Eigen::VectorXd sosfilt(const Sos& sos, Eigen::Ref<const Eigen::VectorXd> x);

enum class PadType { odd, even, constant, none };
PadType parse_pad_type(const std::string& name);  // "odd" ... "none" (UsageError)

struct PadOptions {
  PadType type = PadType::odd;
  int padlen = -1;  // -1: SciPy's default, default_padlen(sos)
};
// sosfiltfilt's default: 3 * (2 * sections + 1 - min(#(b2 == 0), #(a2 == 0))).
int default_padlen(const Sos& sos);
// The pad length used for `pad` (0 for PadType::none).
int effective_padlen(const Sos& sos, const PadOptions& pad);

// Zero-phase forward-backward filtering of a whole signal, as scipy.signal.sosfiltfilt: the
// signal is extended by padlen samples at each end (odd/even/constant), filtered forwards
// from the steady state (sosfilt_zi) of the first sample, backwards from that of the last
// forward output, and the pads removed. The recursion runs in delta form for sections with
// poles near z = 1 (see filter.cpp), so it is more accurate than SciPy's; the two agree to
// ~1e-11 of the peak (tested at 1e-9). Throws DataError if x.size() <= padlen (as SciPy).
Eigen::VectorXd filtfilt(const Sos& sos, Eigen::Ref<const Eigen::VectorXd> x, PadOptions pad = {});

// Longest pad (--padlen) and overlap (settle_length) a ZeroPhaseFilter accepts, in samples: with
// more, the cut-off is too low for the rate (memory is ~8 bytes x channels x this).
inline constexpr Eigen::Index kMaxFilterSpan = Eigen::Index{1} << 24;

// Samples after which the effect of a wrong initial state on the output has decayed below
// `tolerance` (relative): from the largest pole radius r, log(tolerance) / log(r), with margin
// for near-repeated poles. This is the overlap of the blocks of ZeroPhaseFilter.
Eigen::Index settle_length(const Sos& sos, double tolerance = 1e-17);

// Zero-phase filtering of a stream of any length in bounded memory, equal to filtfilt() of the
// whole signal to ~1e-15 of its peak (tested at 1e-12).
//
// Why it works: the forward output at sample i depends on the input before i only through a
// state whose influence decays like r^k (r = largest pole radius < 1); likewise the backward
// pass and the future. So output block [a, b) is computed exactly enough from the extended
// input [a - L, b + L) alone, L = settle_length(sos), starting each pass from the sosfilt_zi
// steady state of its first sample, and exactly like SciPy at the two ends of the signal.
// Blocks are independent: they are filtered four at a time in SIMD lanes and on several
// threads. Memory is about 4 * threads blocks of input and output plus lane buffers of
// 4 * (block + 2 L) samples per thread, whatever the stream length (docs/dsp.md: 351 MB for
// the paper's filter on 2 channels at 20 625 Hz).
class ZeroPhaseFilter : public stage::Kernel {
 public:
  using Workspace = std::vector<detail::BigVector>;
  struct Options {
    PadOptions pad;
    Eigen::Index block = 0;    // output samples per block; 0: max(4 L, 65536)
    Eigen::Index overlap = 0;  // L; 0: settle_length(sos)
    int threads = 0;           // 0: std::thread::hardware_concurrency()
    // Lane buffers (one per thread) to share with filters that never run at the same time,
    // such as the cascade of rtw-integrate's drift high-passes; null: the filter's own.
    std::shared_ptr<Workspace> workspace;
  };
  ZeroPhaseFilter(Sos sos, int channels, Options options);
  ZeroPhaseFilter(Sos sos, int channels) : ZeroPhaseFilter(std::move(sos), channels, Options{}) {}

  int channels() const { return channels_; }
  // Appends frames (rows) of the channels (columns); returns the output frames ready so far.
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override;
  // Declares the end of the signal and returns the rest of the output. Throws DataError if the
  // signal is not longer than the pad length.
  Eigen::MatrixXd finish() override;
  Eigen::Index overlap() const { return overlap_; }
  Eigen::Index block() const { return block_; }
  Eigen::Index padlen() const { return padlen_; }

 private:
  struct Job {
    int channel;
    Eigen::Index s, e, a, b;  // extended-signal span filtered [s, e), kept [a, b)
  };
  void append(const Eigen::Ref<const Eigen::MatrixXd>& x);
  void end();
  void fill_left_pad();
  void run(bool final);
  void run_jobs(const std::vector<Job>& jobs);

  Sos sos_;
  std::shared_ptr<const Recursion> recursion_;
  int channels_, threads_;
  PadType pad_type_;
  Eigen::Index padlen_, overlap_, block_;
  Eigen::Index n_in_ = 0;        // input samples per channel so far
  Eigen::Index base_ = 0;        // extended-signal index of buf_[c][0]
  Eigen::Index next_block_ = 0;  // first output block not yet computed
  Eigen::Index total_ = -1;      // extended length, known after finish()
  bool left_done_ = false, finished_ = false;
  std::vector<detail::BigVector> buf_;  // extended input per channel, from base_
  std::vector<detail::BigVector> out_;  // finished output per channel
  std::shared_ptr<Workspace> work_;     // lane buffers, one per thread
};

// The record a zero-phase filter with a low edge can carry (rtw-filter(1), rtw-integrate(1)):
// at least one period of the low edge, 1 / low_edge (the lowest frequency the filter passes is
// then a whole cycle in the record, not a trend the filter turns into its own transient: over
// one period the pole pair of a 2nd-order Butterworth high-pass decays by exp(-2 pi / sqrt 2),
// 1.2 %), and more samples than the zero-phase padding (padlen, as sosfiltfilt). In samples at
// `rate`: max(ceil(rate / low_edge), padlen + 1); low_edge 0: no low edge, padlen + 1.
Eigen::Index min_record_frames(double low_edge, double rate, Eigen::Index padlen);

// A Kernel that counts the frames through it and, at finish(), refuses a record shorter than
// min_record_frames with one line giving the record's length and the length needed, in the
// axis unit (s or m), before the wrapped kernel sees the end. A stage knows the length only
// at the end: the driver then commits no output.
class RecordLengthCheck : public stage::Kernel {
 public:
  struct Rule {
    double low_edge = 0;      // Hz (cycles/m); 0: none
    Eigen::Index padlen = 0;  // zero-phase padding, samples
    double rate = 0;
    std::string axis_unit = "s";    // s or m
    std::string what = "low edge";  // names the edge in the message
  };
  RecordLengthCheck(std::unique_ptr<stage::Kernel> k, Rule rule);
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override;
  Eigen::MatrixXd finish() override;

 private:
  std::unique_ptr<stage::Kernel> k_;
  Rule rule_;
  Eigen::Index frames_ = 0;
};

// Causal streaming filter (sosfilt with zero initial state, state carried across blocks).
class CausalFilter : public stage::Kernel {
 public:
  CausalFilter(Sos sos, int channels);
  // Filters the columns of x in place.
  void process(Eigen::Ref<Eigen::MatrixXd> x);
  // The Kernel interface: the filtered columns at once; nothing is held back.
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override;
  Eigen::MatrixXd finish() override {
    return Eigen::MatrixXd(0, static_cast<Eigen::Index>(state_.size()));
  }

 private:
  Sos sos_;
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>> state_;
};

}  // namespace rtw::dsp
