// rtw-defects' decision rules (defects.cpp), which the route that computes the journey's
// numbers (defects_stream.cpp) applies, and tests/unit/test_defects_stream.cpp's whole-profile
// oracle with it: the template bank, the judgement of one candidate, the order in which
// candidates take their place, the corrugation patch of a run of high band RMS, and the final
// assembly. Private to librtw.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "rtw/condition/defects.hpp"
#include "rtw/dsp/filter.hpp"

namespace rtw::condition::detail {

enum class Shape { raised_cosine, cusp };

// A template over [-L, L]: the dip with the part a local level and a local curvature explain
// (span{1, u^2}) projected out, so that the long waves of the track do not look like a defect.
// Then z = -d dip + a + b u^2 + noise has the least-squares depth d = -<t, z> / <t, t>.
struct Template {
  Shape shape;
  double length;
  Eigen::Index half;  // samples each side
  Eigen::VectorXd t;  // 2 half + 1
  double norm2 = 0;   // <t, t>
};

// The bank searched on a profile of n grid points `spacing` apart (templates at least four
// samples long and shorter than half the profile).
std::vector<Template> template_bank(double spacing, Eigen::Index n, const DetectOptions& o);

// The element at rank size / 2 (std::nth_element); NaN for none.
double median(std::vector<double> v);
double confidence(double score, double threshold);

// The high-pass the profile is searched after (empty: none) and the corrugation band-pass
// (empty: the grid cannot hold the band).
dsp::Sos search_highpass(double spacing, const DetectOptions& o);
dsp::Sos corrugation_bandpass(double spacing, const DetectOptions& o);
// The corrugation window in samples.
Eigen::Index corrugation_window(double spacing, const DetectOptions& o);
// UsageError unless the zero-phase filter `design(spacing)` settles within dsp::kMaxFilterSpan
// samples: "GRID SPACING m is too fine for FILTER: at least LEAST m" (GRID: the option that
// set the grid, or what did).
void require_settles(const std::function<dsp::Sos(double)>& design, double spacing,
                     const std::string& grid, const std::string& filter);

// The responses around a candidate, held over global grid indices [lo, hi) of a profile of n
// points: per template the least-squares depth and its robust SNR (depth / sigma), the score
// (the best |SNR| among the templates deep enough), and the profile over [zlo, zhi).
struct ResponseView {
  Eigen::Index n = 0, lo = 0, hi = 0;
  std::vector<const double*> depth, snr;  // [k][j - lo]
  const double* score = nullptr;          // [j - lo]
  const double* z = nullptr;              // [j - zlo]
  Eigen::Index zlo = 0, zhi = 0;
  double start = 0, spacing = 0;
};
// The samples each side a candidate's judgement looks at (the local maximum, the templates'
// best positions), and the profile samples beyond those (the longest template's half).
Eigen::Index candidate_reach(const std::vector<Template>& bank, double spacing);
Eigen::Index longest_half(const std::vector<Template>& bank);
// Whether i is a candidate (a local maximum of the score above the threshold, within 2 cm).
bool is_candidate(const ResponseView& v, Eigen::Index i, const DetectOptions& o);

// A candidate: its index, its score, and the defect its best-fitting template makes (none: no
// template detects it at its best position).
struct Candidate {
  Eigen::Index i = 0;
  double score = 0;
  std::optional<Detection> d;
};
Candidate judge(const std::vector<Template>& bank, const ResponseView& v, Eigen::Index i, int rail,
                const DetectOptions& o);

// The candidates (in the order of their indices) in the order of their score, each taking its
// place unless a stronger one already holds it: the isolated defects.
std::vector<Detection> place(std::vector<Candidate> candidates);

// The corrugation defect of a run [i, j) of band RMS above the level (positions x_i, x_{j-1};
// the run's RMS values; the zero crossings of the band inside it; the journey's median RMS).
Detection corrugation_patch(int rail, double x_first, double x_last, std::vector<double> run,
                            int crossings, double base, const DetectOptions& o);

// The corrugation patches and the isolated defects as one list sorted by position (the defects
// inside a patch dropped, runs of short dips merged into patches).
std::vector<Detection> assemble(std::vector<Detection> corrugation,
                                const std::vector<Detection>& isolated, const DetectOptions& o);

}  // namespace rtw::condition::detail
