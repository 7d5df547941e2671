// rtw-defects(1)'s decisions, written once: the template bank, the judgement of a candidate,
// the placement of the isolated defects, the corrugation patch, the final assembly and the
// fusion of journeys; its options and their checks; the CSV. The journey's numbers the
// decisions are made on come from defects_stream.cpp.
#include "rtw/condition/defects.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <numbers>

#include "defects_detail.hpp"
#include "rtw/cli/cli.hpp"
#include "rtw/convert/csv.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/error.hpp"

namespace rtw::condition {
namespace detail {

namespace {

constexpr double kPi = std::numbers::pi;

// The unit-depth dip of a shape (positive downwards), as rtw-synth's Defect::height draws it.
double dip(Shape s, double xi) {
  if (std::abs(xi) >= 0.5) return 0.0;
  if (s == Shape::raised_cosine) return 0.5 * (1 + std::cos(2 * kPi * xi));
  const double r = 1 - 2 * std::abs(xi);
  return r * r;
}

Eigen::VectorXd project_out_level_and_curvature(Eigen::VectorXd v, Eigen::Index half,
                                                double spacing) {
  const Eigen::Index n = v.size();
  Eigen::MatrixXd basis(n, 2);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double u = spacing * static_cast<double>(j - half);
    basis(j, 0) = 1;
    basis(j, 1) = u * u;
  }
  const Eigen::VectorXd coef = basis.colPivHouseholderQr().solve(v);
  return v - basis * coef;
}

Template make_template(Shape shape, double length, double spacing) {
  Template m{shape, length, std::max<Eigen::Index>(2, std::lround(length / spacing)), {}, 0};
  Eigen::VectorXd h(2 * m.half + 1);
  for (Eigen::Index j = 0; j < h.size(); ++j)
    h[j] = dip(shape, spacing * static_cast<double>(j - m.half) / length);
  m.t = project_out_level_and_curvature(h, m.half, spacing);
  m.norm2 = m.t.squaredNorm();
  return m;
}

// The energy a template takes out of the profile around sample i when fitted, with a level and
// a curvature, over a common window of `half` samples each side (the longest template's): the
// generalised likelihood ratio of "this defect here" in white noise, comparable across lengths
// and shapes because every template is judged on the same stretch of profile. `window`: the
// profile over [i - half, i + half].
double explained_energy(const Template& m, const Eigen::Ref<const Eigen::VectorXd>& window,
                        Eigen::Index half, double spacing) {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(2 * half + 1);
  for (Eigen::Index j = -m.half; j <= m.half; ++j)
    v[half + j] = dip(m.shape, spacing * static_cast<double>(j) / m.length);
  v = project_out_level_and_curvature(v, half, spacing);
  const double vv = v.squaredNorm(), c = v.dot(window);
  return vv > 0 ? c * c / vv : 0;
}

DefectKind kind_of(Shape s, double length, double depth, const DetectOptions& o) {
  if (s == Shape::cusp && length >= 0.5 && depth > 0) return DefectKind::dipped_joint;
  if (length <= o.squat_length) return DefectKind::squat;  // the ABA of an impact: either sign
  return DefectKind::weld;
}

// A run of short dips close together is a corrugation patch the band RMS missed (at low speed
// the gear-mesh tone, whose wavelength is the wheel circumference over the teeth, 4.5 cm at any
// speed, lifts the band's median): at least `corrugation_run` of them, each within
// `corrugation_gap` of the next, become one corrugation defect.
std::vector<Detection> merge_short_runs(const std::vector<Detection>& sorted,
                                        const DetectOptions& o) {
  std::vector<Detection> out;
  for (std::size_t i = 0; i < sorted.size();) {
    std::size_t j = i + 1;
    if (sorted[i].kind == DefectKind::squat)
      while (j < sorted.size() && sorted[j].kind == DefectKind::squat &&
             sorted[j].position - sorted[j - 1].position <= o.corrugation_gap)
        ++j;
    if (j - i < static_cast<std::size_t>(o.corrugation_run)) {
      out.insert(out.end(), sorted.begin() + static_cast<std::ptrdiff_t>(i),
                 sorted.begin() + static_cast<std::ptrdiff_t>(j));
      i = j;
      continue;
    }
    Detection c = sorted[i];
    c.kind = DefectKind::corrugation;
    const double lo = sorted[i].position, hi = sorted[j - 1].position;
    c.position = 0.5 * (lo + hi), c.length = hi - lo, c.wavelength = 0;
    std::vector<double> depth, score;
    for (std::size_t k = i; k < j; ++k)
      depth.push_back(std::abs(sorted[k].depth)), score.push_back(sorted[k].score);
    c.depth = median(depth), c.score = median(score);
    c.confidence = confidence(c.score, o.threshold);
    out.push_back(c);
    i = j;
  }
  return out;
}

}  // namespace

std::vector<Template> template_bank(double spacing, Eigen::Index n, const DetectOptions& o) {
  std::vector<Template> bank;
  for (Shape s : {Shape::raised_cosine, Shape::cusp})
    for (double l : o.lengths)
      if (l >= 4 * spacing && 2 * l < spacing * static_cast<double>(n))
        bank.push_back(make_template(s, l, spacing));
  return bank;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double confidence(double score, double threshold) {
  return score * score / (score * score + threshold * threshold);
}

dsp::Sos search_highpass(double spacing, const DetectOptions& o) {
  if (!(o.highpass_wavelength > 0)) return {};
  return dsp::design_butterworth(2, dsp::BandType::highpass, {1.0 / o.highpass_wavelength},
                                 1.0 / spacing);
}

dsp::Sos corrugation_bandpass(double spacing, const DetectOptions& o) {
  const double rate = 1.0 / spacing;
  if (!(1.0 / o.corrugation_lo < 0.45 * rate)) return {};  // the grid cannot hold the band
  return dsp::design_butterworth(2, dsp::BandType::bandpass,
                                 {1.0 / o.corrugation_hi, 1.0 / o.corrugation_lo}, rate);
}

Eigen::Index corrugation_window(double spacing, const DetectOptions& o) {
  return std::max<Eigen::Index>(2, std::lround(o.corrugation_window / spacing));
}

void require_settles(const std::function<dsp::Sos(double)>& design, double spacing,
                     const std::string& grid, const std::string& filter) {
  // The filters' settling grows as wavelength / spacing: past dsp::kMaxFilterSpan samples a
  // ZeroPhaseFilter refuses the cut-off, an option the user never gave.
  auto settles = [&](double s) {
    try {
      return dsp::settle_length(design(s)) <= dsp::kMaxFilterSpan;
    } catch (const DataError&) {  // (a grid so fine that the poles round onto the unit circle)
      return false;
    }
  };
  if (settles(spacing)) return;
  // The finest grid that settles, by bisection in log spacing, rounded up to two digits.
  double lo = spacing, hi = spacing;
  while (!settles(hi) && hi < 1e300) hi *= 16;
  for (int k = 0; k < 80 && hi > lo * (1 + 1e-6); ++k) {
    const double mid = std::sqrt(lo * hi);
    (settles(mid) ? hi : lo) = mid;
  }
  const double unit = std::pow(10.0, std::floor(std::log10(hi)) - 1);
  char least[32];
  std::snprintf(least, sizeof least, "%.2g", std::ceil(hi / unit) * unit);
  throw UsageError(grid + " " + format_number(spacing) + " m is too fine for " + filter +
                   ": at least " + format_number(std::strtod(least, nullptr)) + " m");
}

Eigen::Index longest_half(const std::vector<Template>& bank) {
  Eigen::Index common = 0;
  for (const auto& m : bank) common = std::max(common, m.half);
  return common;
}

Eigen::Index candidate_reach(const std::vector<Template>& bank, double spacing) {
  const Eigen::Index r = std::max<Eigen::Index>(1, std::lround(0.02 / spacing));
  return r + std::max<Eigen::Index>(1, longest_half(bank) / 4) + 1;
}

bool is_candidate(const ResponseView& v, Eigen::Index i, const DetectOptions& o) {
  const double s = v.score[i - v.lo];
  if (s < o.threshold) return false;
  const Eigen::Index r = std::max<Eigen::Index>(1, std::lround(0.02 / v.spacing));
  const Eigen::Index a = std::max<Eigen::Index>(0, i - r), b = std::min(v.n - 1, i + r);
  return Eigen::Map<const Eigen::VectorXd>(v.score + (a - v.lo), b - a + 1).maxCoeff() == s;
}

Candidate judge(const std::vector<Template>& bank, const ResponseView& v, Eigen::Index i, int rail,
                const DetectOptions& o) {
  Candidate c{i, v.score[i - v.lo], std::nullopt};
  const Eigen::Index common = longest_half(bank), n = v.n;
  // Shape and length: the template that takes the most energy out of the profile over the
  // longest template's window (the least-squares fit with a level and a curvature), among
  // those that detect it at their best position within a quarter of their length.
  struct Fit {
    std::size_t k;
    Eigen::Index at;
    double energy;
  };
  std::vector<Fit> fits;
  for (std::size_t k = 0; k < bank.size(); ++k) {
    const double* snr = v.snr[k] - v.lo;  // indexed by grid point
    const double* depth = v.depth[k] - v.lo;
    const Eigen::Index q = std::max<Eigen::Index>(1, bank[k].half / 4);
    Eigen::Index best = -1;
    for (Eigen::Index j = std::max<Eigen::Index>(0, i - q); j <= std::min(n - 1, i + q); ++j)
      if (std::isfinite(snr[j]) && (best < 0 || std::abs(snr[j]) > std::abs(snr[best]))) best = j;
    if (best < 0 || std::abs(snr[best]) < o.threshold || std::abs(depth[best]) < o.min_depth)
      continue;
    double energy = 0;
    if (best - common >= 0 && best + common < n)
      energy = explained_energy(
          bank[k], Eigen::Map<const Eigen::VectorXd>(v.z + (best - common - v.zlo), 2 * common + 1),
          common, v.spacing);
    fits.push_back({k, best, energy});
  }
  const Fit* chosen = nullptr;
  for (const auto& f : fits)
    if (!chosen || f.energy > chosen->energy) chosen = &f;
  if (!chosen) return c;
  const Template& m = bank[chosen->k];
  Detection d;
  d.rail = rail;
  d.position = v.start + v.spacing * static_cast<double>(chosen->at);
  d.length = m.length;
  d.depth = v.depth[chosen->k][chosen->at - v.lo];
  d.kind = kind_of(m.shape, m.length, d.depth, o);
  d.score = c.score;
  d.confidence = confidence(d.score, o.threshold);
  c.d = d;
  return c;
}

std::vector<Detection> place(std::vector<Candidate> cand) {
  std::sort(cand.begin(), cand.end(), [](auto& a, auto& b) { return a.score > b.score; });
  std::vector<Detection> out;
  for (const auto& c : cand) {
    if (!c.d) continue;
    const Detection& d = *c.d;
    // One defect per place: a stronger one already found here takes it.
    // Within 2 lengths (the template window is +-length; the high-pass undershoots beyond it)
    // a much weaker one is a side lobe.
    const bool taken = std::any_of(out.begin(), out.end(), [&](const Detection& e) {
      const double gap = std::abs(e.position - d.position);
      return gap < 0.5 * (e.length + d.length) ||
             (gap < 2 * std::max(e.length, d.length) && d.score < 0.5 * e.score);
    });
    if (!taken) out.push_back(d);
  }
  return out;
}

Detection corrugation_patch(int rail, double x_first, double x_last, std::vector<double> run,
                            int crossings, double base, const DetectOptions& o) {
  Detection d;
  d.rail = rail;
  d.kind = DefectKind::corrugation;
  d.position = 0.5 * (x_first + x_last);
  d.length = x_last - x_first;
  const double r = median(std::move(run));
  d.depth = std::sqrt(2.0) * r;  // the amplitude of a sine of that RMS
  d.wavelength = crossings > 0 ? 2 * d.length / crossings : 0;
  d.score = base > 0 ? r / base : o.corrugation_ratio * 10;
  d.confidence = confidence(d.score, o.corrugation_ratio);
  return d;
}

std::vector<Detection> assemble(std::vector<Detection> out, const std::vector<Detection>& isolated,
                                const DetectOptions& o) {
  // Inside a corrugation patch every trough looks like a short dip, and its ends like shallow
  // ones: those are the patch.
  const std::size_t patches = out.size();
  for (const auto& d : isolated) {
    const bool in_patch =
        std::any_of(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(patches), [&](auto& c) {
          return c.kind == DefectKind::corrugation &&
                 std::abs(d.position - c.position) <= 0.5 * c.length &&
                 (d.length <= 0.1 || std::abs(d.depth) < 3 * c.depth);
        });
    if (!in_patch) out.push_back(d);
  }
  std::sort(out.begin(), out.end(), [](auto& a, auto& b) { return a.position < b.position; });
  return merge_short_runs(out, o);
}

}  // namespace detail

using detail::median;

void DetectOptions::validate() const {
  if (!(threshold > 0) || !(min_depth >= 0) || lengths.empty())
    throw UsageError("--threshold must be positive and --min-depth not negative");
}

void DefectsOptions::validate() const {
  if (!(tolerance > 0)) throw UsageError("--tolerance must be positive");
  detect.validate();
  track.validate();
}

void DefectsOptions::register_on(cli::Parser& p) {
  p.option("channel", &channels, "NAME[:RAIL]",
           "search this channel (ABA m/s^2 or profile m; repeatable; without it aba_left and "
           "aba_right)");
  p.option("threshold", &detect.threshold, "S",
           "detection threshold in robust standard deviations");
  p.option("min-depth", &detect.min_depth, "M", "smallest depth reported, m");
  p.option("tolerance", &tolerance, "M", "fusion distance of repeated journeys, m");
  track.register_on(p, true);
}

std::vector<Detection> fuse(const std::vector<JourneyDefects>& journeys, double tolerance) {
  struct Seen {
    Detection d;
    std::size_t journey;
  };
  std::vector<Seen> all;
  for (std::size_t j = 0; j < journeys.size(); ++j)
    for (const auto& d : journeys[j].defects) all.push_back({d, j});
  std::sort(all.begin(), all.end(), [](const Seen& a, const Seen& b) {
    return a.d.rail != b.d.rail ? a.d.rail < b.d.rail : a.d.position < b.d.position;
  });
  std::vector<Detection> out;
  for (std::size_t i = 0; i < all.size();) {
    // A cluster: consecutive detections of the rail each close to the cluster's first.
    std::size_t j = i + 1;
    auto close = [&](const Detection& a, const Detection& b) {
      return a.rail == b.rail && std::abs(a.position - b.position) <=
                                     std::max({tolerance, 0.5 * a.length, 0.5 * b.length});
    };
    while (j < all.size() && close(all[i].d, all[j].d)) ++j;
    Detection f = all[i].d;
    std::vector<double> depth, length, wavelength;
    std::vector<std::size_t> seen_by;
    double wsum = 0, xsum = 0, miss = 1;
    std::vector<double> kind_weight(4, 0.0);
    for (std::size_t k = i; k < j; ++k) {
      const Detection& d = all[k].d;
      depth.push_back(d.depth), length.push_back(d.length), wavelength.push_back(d.wavelength);
      const double w = std::max(d.confidence, 1e-6);
      wsum += w, xsum += w * d.position;
      miss *= 1 - d.confidence;
      kind_weight[static_cast<std::size_t>(d.kind)] += 1 + 1e-3 * d.confidence;
      if (std::find(seen_by.begin(), seen_by.end(), all[k].journey) == seen_by.end())
        seen_by.push_back(all[k].journey);
      f.score = std::max(f.score, d.score);
    }
    f.position = xsum / wsum;
    f.depth = median(depth), f.length = median(length), f.wavelength = median(wavelength);
    f.kind = static_cast<DefectKind>(std::max_element(kind_weight.begin(), kind_weight.end()) -
                                     kind_weight.begin());
    f.confidence = 1 - miss;
    f.journeys = static_cast<int>(seen_by.size());
    f.passes = 0;
    for (const auto& jd : journeys)
      f.passes += f.position >= jd.lo[f.rail] && f.position <= jd.hi[f.rail];
    f.passes = std::max(f.passes, f.journeys);
    out.push_back(f);
    i = j;
  }
  std::sort(out.begin(), out.end(), [](auto& a, auto& b) {
    return a.rail != b.rail ? a.rail < b.rail : a.position < b.position;
  });
  return out;
}

std::vector<std::pair<std::string, int>> defect_channels(const Header& h,
                                                         const std::vector<std::string>& asked) {
  std::vector<std::pair<std::string, int>> out;
  if (asked.empty()) {
    const auto names = h.names();
    for (const char* n : {"aba_left", "aba_right"})
      if (std::find(names.begin(), names.end(), n) != names.end()) out.emplace_back(n, rail_of(n));
    if (out.empty()) throw DataError("no aba_left or aba_right channel: name one with --channel");
    return out;
  }
  for (const auto& a : asked) {
    const auto colon = a.rfind(':');
    if (colon == std::string::npos) {
      out.emplace_back(a, rail_of(a));
      continue;
    }
    const std::string rail = a.substr(colon + 1);
    if (rail != "left" && rail != "right")
      throw UsageError("--channel " + a + ": the rail after ':' must be left or right");
    out.emplace_back(a.substr(0, colon), rail == "right" ? 1 : 0);
  }
  return out;
}

int rail_of(const std::string& channel) {
  return channel.find("right") != std::string::npos ? 1 : 0;
}

std::string defects_csv(const std::vector<Detection>& defects) {
  std::string out =
      csv_line(std::vector<std::string>{"rail", "kind", "position", "length", "depth", "wavelength",
                                        "confidence", "journeys", "passes", "score"});
  auto rounded = [](double v, int decimals) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return std::string(buf);
  };
  for (const auto& d : defects)
    out += csv_line(std::vector<std::string>{
        d.rail == 0 ? "left" : "right", synth::to_string(d.kind), rounded(d.position, 3),
        rounded(d.length, 3), rounded(d.depth, 7), rounded(d.wavelength, 4),
        rounded(d.confidence, 3), std::to_string(d.journeys), std::to_string(d.passes),
        rounded(d.score, 1)});
  return out;
}

}  // namespace rtw::condition
