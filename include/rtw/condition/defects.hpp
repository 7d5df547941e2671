// Isolated rail defects along the track (rtw-defects(1)): a matched-filter bank on the profile
// along the track, the kinds of rtw-synth(1) (welds, dipped joints, squats, corrugation), and
// the fusion of repeated journeys over the same track into one list.
#pragma once

#include <Eigen/Core>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "rtw/condition/track.hpp"
#include "rtw/io/io.hpp"
#include "rtw/stream/stream.hpp"
#include "rtw/synth/synth.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw::condition {

using synth::DefectKind;

struct DetectOptions {
  // The profile searched is high-passed first (second-order Butterworth, zero-phase) at this
  // wavelength (m), so a profile with the track's long waves (a trolley's, the truth) is
  // searched like the ABA route's, which its drift suppression high-passes at the same 5 m.
  double highpass_wavelength = 5;
  // A defect is reported where the least-squares depth of a template is this many robust
  // standard deviations (1.4826 MAD along the journey, per template) away from zero.
  double threshold = 5;
  // m: shallower isolated defects are not reported. 0: the ABA route underestimates short
  // defects (a squat's depth by a factor of about ten), so the threshold alone decides.
  double min_depth = 0;
  // Template lengths (m): squats (2-4 cm) to dipped joints (about 1 m).
  std::vector<double> lengths = {0.02, 0.025, 0.03, 0.04, 0.05, 0.065, 0.08, 0.1, 0.13, 0.16,
                                 0.2,  0.25,  0.32, 0.4,  0.5,  0.63,  0.8,  1.0, 1.25};
  double squat_length = 0.1;  // m: a defect up to this long is a squat, longer a weld
  // Corrugation: band 2.5-12 cm wavelength, RMS over a moving window, reported where it stays
  // above corrugation_ratio times its median along the journey (and above corrugation_min_rms)
  // for at least corrugation_min_length.
  double corrugation_lo = 0.025, corrugation_hi = 0.12;
  double corrugation_window = 0.5;      // m
  double corrugation_ratio = 3;         // x the median band RMS
  double corrugation_min_rms = 3e-6;    // m
  double corrugation_min_length = 1.0;  // m
  // A run of at least corrugation_run squat-like dips, each within corrugation_gap metres of
  // the next, is a corrugation patch too.
  int corrugation_run = 5;
  double corrugation_gap = 0.8;
  // UsageError unless the threshold is positive, the minimum depth not negative and there are
  // template lengths.
  void validate() const;
};

struct Detection {
  int rail = 0;  // 0 left, 1 right
  DefectKind kind = DefectKind::weld;
  double position = 0;    // m on the track, centre
  double length = 0;      // m
  double depth = 0;       // m, positive a dip, negative a bump; the amplitude for corrugation
  double wavelength = 0;  // m, corrugation only
  double score = 0;       // detection statistic: robust standard deviations (or RMS ratio)
  double confidence = 0;  // 0..1, score^2 / (score^2 + threshold^2); fused: 1 - prod(1 - c)
  int journeys = 1;       // journeys that saw it
  int passes = 1;         // journeys that covered its position
};

// The defects of one rail's profile along the track, sorted by position: the route of
// find_defects_stream over a profile already in memory.
std::vector<Detection> detect(const TrackProfile& profile, int rail, const DetectOptions& o);

// One journey's detections and the span of track (m) each rail's profile covered.
struct JourneyDefects {
  std::vector<Detection> defects;
  double lo[2] = {0, 0}, hi[2] = {-1, -1};  // per rail; hi < lo: not covered
};

// Repeated journeys: detections of the same rail within `tolerance` metres (or half the
// defect's length, if longer) are one defect: position the confidence-weighted mean, depth,
// length and wavelength the medians, kind the most frequent, confidence 1 - prod(1 - c_i),
// `journeys` the journeys that saw it, `passes` those that covered its position.
std::vector<Detection> fuse(const std::vector<JourneyDefects>& journeys, double tolerance);

// Everything rtw-defects(1) is told.
struct DefectsOptions {
  TrackOptions track;
  DetectOptions detect;
  // Channels to search, each NAME or NAME:left / NAME:right (the rail; default from the name).
  // Empty: aba_left and aba_right where the stream has them.
  std::vector<std::string> channels;
  // m, the fusion distance of repeated journeys: one journey's positions scatter by up to
  // +-0.3 m about the truth (the GNSS drift one alignment shift cannot remove).
  double tolerance = 0.5;
  // The options as rtw-defects(1) names them (--channel, --threshold, ...).
  void register_on(cli::Parser& p);
  // Every option's range checked, once, before a journey is read: UsageError naming the option.
  // (Whether the grid is too fine for the high-passes is known from a journey's header: the
  // route checks that before the journey's frames are read.)
  void validate() const;
};

// The defects of one journey on every channel asked for: find_defects_stream over the frames
// in memory (the same detections). Throws DataError without a source.
JourneyDefects find_defects(const Signal& journey, const DefectsOptions& o);

// The channels searched and their rails (0 left, 1 right): `asked` (NAME or NAME:left /
// NAME:right, the rail otherwise from the name), or aba_left and aba_right where the stream has
// them.
std::vector<std::pair<std::string, int>> defect_channels(const Header& h,
                                                         const std::vector<std::string>& asked);

// The defects of the journey `reader` reads, in memory independent of the journey's length
// (docs/condition.md, "Streaming"): the one route of the detection. The journey is read once: each
// channel's profile along the track is made as it streams (dsp::SpaceMapper, the ABA's double
// integration by dsp::Integrator) into an unlinked temporary file, high-passed and band-passed by
// dsp::ZeroPhaseFilter into two more; the templates' depth series are computed in blocks of `block`
// points (FFTs, overlapping by the longest template and what a candidate looks at), their
// whole-journey medians and MADs and the band RMS's median taken exactly by stats::exact_medians
// over passes of those blocks, then a last pass judges the candidates. The detections are those of
// the profile searched whole (the decisions are the same functions of the same numbers, which
// differ only by the block filters' and block FFTs' rounding, ~1e-15 of the peak;
// tests/unit/test_defects_stream.cpp holds that whole-profile route as its oracle). `frames`, if
// given (one column per channel), receives every frame read (for --marks from standard input).
// Temporary disk: 8 bytes x grid points x (channels + 2).
struct DefectsStreamOptions {
  Eigen::Index block = 65536;  // FFT length of the correlation blocks (a power of 2)
  std::size_t collect = std::size_t{1} << 16;  // stats::exact_medians' gathering bound
};
JourneyDefects find_defects_stream(StreamReader& reader, const DefectsOptions& o,
                                   const DefectsStreamOptions& so = {},
                                   SpillFile* frames = nullptr);

// The detections as per-frame channels of a journey, a block at a time: the header of the
// journey with a channel defect_left / defect_right (unit m) for each rail searched, then each
// block of frames with them appended: the depth (m) of the last defect of the list on that
// rail whose extent holds the frame's track position, 0 elsewhere.
class MarksWriter {
 public:
  MarksWriter(const Header& journey, const std::vector<Detection>& defects,
              const DefectsOptions& o);
  const Header& header() const { return header_; }
  Frames operator()(const Frames& journey_frames) const;

 private:
  static constexpr double kBucket = 0.5;  // m
  Header header_;
  std::vector<Detection> defects_;
  std::vector<int> rails_;
  int position_ = 0;
  double shift_ = 0;
  std::unordered_map<long long, std::vector<std::size_t>> buckets_;  // 2 bucket + rail
};

// Writes the journey with the marks' channels to `output` (committed at the end), a block at a
// time, with the `history` line: the journey read again from the file `path`, or, if `kept` is
// given, from the frames find_defects_stream kept there (standard input), under `header`.
void write_marks(const std::string& path, const Header& header, const SpillFile* kept,
                 const std::vector<Detection>& defects, const DefectsOptions& o,
                 const std::string& history, const std::string& output);

// The rail of a channel: 1 if its name contains "right", otherwise 0.
int rail_of(const std::string& channel);

// CSV: rail,kind,position,length,depth,wavelength,confidence,journeys,passes,score
// (rail left/right, kinds as in truth/defects.csv of rtw-synth(1)).
std::string defects_csv(const std::vector<Detection>& defects);

// The journey with the marks' channels (MarksWriter over its frames).
Signal with_marks(const Signal& journey, const std::vector<Detection>& defects,
                  const DefectsOptions& o);

// What rtw-defects(1) does with its files: the defects of every journey (`journeys`, "-"
// standard input, none: standard input), each read block by block (find_defects_stream),
// fused and written as CSV to `output`; with `marks` the first journey with its marks channels
// and the `history` line. Errors name their file.
struct DefectsRun {
  std::vector<std::string> journeys;
  std::string output = "-", marks, history;
  // --marks, -o and the journeys (registered after DefectsOptions' options).
  void register_on(cli::Parser& p);
  // UsageError for standard input twice or --marks with more than one journey.
  void validate() const;
  std::vector<std::string> inputs() const;  // the journeys, or "-" for none
};
void run_defects(const DefectsRun& run, const DefectsOptions& o);

}  // namespace rtw::condition
