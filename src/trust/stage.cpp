// The trust decorator of every estimator (rtw/trust/trust.hpp, with_trust): NAME_valid and
// NAME_sd beside each derived channel, streamed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "rtw/error.hpp"
#include "rtw/stage/companions.hpp"
#include "rtw/trust/trust.hpp"

namespace rtw::trust {

namespace {

// Runs of flawed input samples [begin, end), merged, oldest first.
class FlawRuns {
 public:
  void add(Eigen::Index i) {
    if (!runs_.empty() && runs_.back().second == i)
      ++runs_.back().second;
    else
      runs_.push_back({i, i + 1});
  }
  // Whether a flaw lies in [lo, hi]; forgets runs that end before lo (lo never decreases).
  bool any(Eigen::Index lo, Eigen::Index hi) {
    while (!runs_.empty() && runs_.front().second <= lo) runs_.pop_front();
    return !runs_.empty() && runs_.front().first <= hi;
  }

 private:
  std::deque<std::pair<Eigen::Index, Eigen::Index>> runs_;
};

// One derived channel: where its input and output are, its flaws and its SD features.
struct Estimate {
  stage::Stage::Derived at;
  std::optional<int> input_valid;
  FlawRuns flaws;
  std::unique_ptr<LocalPower> input_power, estimate_power;
  stage::FrameQueue input_features, estimate_features;
  std::vector<int> input_k, estimate_k;  // the model's feature index of each power column
  // The input gate: the last sound sample released, the sound ones seen beyond it.
  Eigen::Index last_sound = std::numeric_limits<Eigen::Index>::min() / 2;
  std::deque<Eigen::Index> next_sound;
  std::deque<std::pair<Eigen::Index, double>> restore;  // (frame, input value) the gate changed
};

// The fade of a flawed input sample d samples from the nearest sound one (d >= 1): a raised
// cosine over `taper` samples, then zero.
double fade(Eigen::Index d, Eigen::Index taper) {
  if (d >= taper) return 0;
  return 0.5 *
         (1 + std::cos(std::numbers::pi * static_cast<double>(d) / static_cast<double>(taper)));
}

Frames to_frames(const Eigen::MatrixXd& m) {
  return Frames(m);
}

class TrustStage : public stage::Stage {
 public:
  TrustStage(std::unique_ptr<Stage> inner, Method method, TrustOptions o)
      : inner_(std::move(inner)), method_(std::move(method)), o_(std::move(o)) {}

  Header header(const Header& in) override {
    Header out = inner_->header(in);
    extent_ = method_.response ? band_extent(method_.response(in), in.rate(), o_.validity.band_low)
                               : method_.extent(in);
    if (!o_.sd_model.empty())
      model_ = read_sd_model(o_.sd_model);
    else if (method_.own_sd)
      model_ = method_.own_sd(in);
    speed_ = o_.validity.min_speed > 0 ? in.find_channel("speed") : std::nullopt;
    const auto in_units = in.units();
    const auto names = out.names();
    const auto units = out.units();
    for (const Derived& d : inner_->derived()) {
      if (d.sd >= 0 && model_)
        throw UsageError("--sd-model: this estimator gives its own SD (" + names[d.sd] + ")");
      own_sd_ = own_sd_ || d.sd >= 0;
      auto e = std::make_unique<Estimate>();
      e->at = d;
      e->input_valid = stage::valid_column(in, d.input);
      if (model_) check_units(*model_, o_.sd_model, in_units[d.input], units[d.output]);
      add(out, names[d.output] + stage::kValidSuffix, "-");
      out.set("trust_" + names[d.output], describe(in.rate()));
      if (model_) {
        add(out, names[d.output] + stage::kSdSuffix, units[d.output]);
        features(*e, in.rate());
      }
      estimates_.push_back(std::move(e));
    }
    in_channels_ = in.channels();
    gate_taper_ = std::max<Eigen::Index>(1, std::llround(kGateTaper * in.rate()));
    inner_channels_ = static_cast<int>(names.size());
    out_channels_ = out.channels();
    return out;
  }

  Frames push(const Frames& in) override {
    look_at_input(in);
    take(inner_->push(gate(false)));
    return emit(false);
  }

  Frames finish() override {
    final_ = true;
    for (auto& e : estimates_) {
      if (e->input_power) e->input_features.push(to_frames(e->input_power->finish()));
    }
    take(inner_->push(gate(true)));
    take(inner_->finish());
    for (auto& e : estimates_)
      if (e->estimate_power) e->estimate_features.push(to_frames(e->estimate_power->finish()));
    return emit(true);
  }

  Frames drain() override {
    Frames f = inner_->drain();
    if (f.rows() == 0) return emit(final_);
    take(f);
    return emit(final_);
  }

  std::optional<Header> late_header() const override { return std::nullopt; }
  bool writes_nonfinite() const override { return inner_->writes_nonfinite(); }
  std::vector<Derived> derived() const override { return inner_->derived(); }

 private:
  // The header's record of how the companions were made.
  std::string describe(double rate) const {
    auto seconds = [rate](Eigen::Index n) {
      char b[32];
      std::snprintf(b, sizeof b, "%.3f", static_cast<double>(n) / rate);
      return std::string(b);
    };
    std::string s = "valid where the input from -" + seconds(extent_.before) + " s to +" +
                    seconds(extent_.after) + " s (" + std::to_string(extent_.before) + " and " +
                    std::to_string(extent_.after) + " samples) exists and is sound";
    if (speed_) s += ", speed >= " + format_number(o_.validity.min_speed) + " m/s";
    if (o_.validity.clip > 0) s += ", |input| < " + format_number(o_.validity.clip);
    s += "; sd: ";
    s += own_sd_               ? "the estimator's own"
         : !model_             ? "none (no SD model)"
         : o_.sd_model.empty() ? "the method's own model"
                               : "the SD model " + o_.sd_model;
    return s;
  }

  // A model file of other units is the file's fault: the error names it (the method's own model
  // is the input's: no source, the driver names the input).
  static void check_units(const SdModel& m, const std::string& file, const std::string& input,
                          const std::string& unit) {
    if (m.input_unit != input || m.unit != unit)
      throw DataError(file, "the SD model is for " + m.input_unit + " -> " + m.unit +
                                ", the estimate is " + input + " -> " + unit);
  }

  static void add(Header& h, const std::string& name, const std::string& unit) {
    const auto names = h.names();
    if (std::find(names.begin(), names.end(), name) != names.end())
      throw DataError("the stream has a channel '" + name + "' already (remove it, or --no-trust)");
    h.add_channel(name, unit);
  }

  void features(Estimate& e, double rate) {
    std::vector<std::pair<double, double>> in_bands, est_bands;
    for (std::size_t k = 0; k < model_->features.size(); ++k) {
      const SdFeature& f = model_->features[k];
      const bool input = f.source == SdFeature::Source::input;
      (input ? in_bands : est_bands).push_back({f.low, f.high});
      (input ? e.input_k : e.estimate_k).push_back(static_cast<int>(k));
    }
    if (!in_bands.empty())
      e.input_power = std::make_unique<LocalPower>(rate, model_->window, in_bands);
    if (!est_bands.empty())
      e.estimate_power = std::make_unique<LocalPower>(rate, model_->window, est_bands);
  }

  // The input's flaws and its SD features.
  void look_at_input(const Frames& in) {
    for (auto& e : estimates_) {
      const int c = e->at.input;
      for (Eigen::Index i = 0; i < in.rows(); ++i) {
        const double x = in(i, c);
        bool flaw = !std::isfinite(x) || (o_.validity.clip > 0 && std::abs(x) >= o_.validity.clip);
        if (speed_) flaw = flaw || !(in(i, *speed_) >= o_.validity.min_speed);
        if (e->input_valid) flaw = flaw || !stage::is_valid(in(i, *e->input_valid));
        if (flaw)
          e->flaws.add(seen_ + i);
        else
          e->next_sound.push_back(seen_ + i);
      }
      if (e->input_power) e->input_features.push(to_frames(e->input_power->push(in.col(c))));
    }
    seen_ += in.rows();
    held_.push(in);
  }

  // The input frames the estimator is given, `taper` frames after they came: each estimate's
  // input faded to zero over its flawed samples (a raised cosine over the taper next to sound
  // ones, zero beyond; a non-finite sample is zero), so that what a method makes of a stop, a
  // clipped run or the garbage of a standstill does not leak through its response into the
  // valid estimate around it (docs/trust.md: double integration's RMSE over the valid samples
  // of whole journeys 0.142 -> 0.095 mm on the training and validation journeys).
  Frames gate(bool final) {
    const Eigen::Index taper = gate_taper_;
    // Whole blocks of kBlockFrames (the reader's), so that the estimator is fed the block sizes
    // it would be fed without the gate: odd sizes fragment the heap of a program whose
    // estimator lags by a long block (rtw-qcar invert's drift filter at 20 625 Hz).
    const Eigen::Index ready = std::max<Eigen::Index>(0, held_.size() - taper);
    const Eigen::Index n = final ? held_.size() : ready / kBlockFrames * kBlockFrames;
    if (n == 0) return Frames(0, in_channels_);
    Frames f = held_.pop(n, in_channels_);
    for (auto& e : estimates_) {
      const int c = e->at.input;
      for (Eigen::Index i = 0; i < n; ++i) {
        const Eigen::Index at = released_ + i;
        while (!e->next_sound.empty() && e->next_sound.front() <= at) {
          e->last_sound = e->next_sound.front();
          e->next_sound.pop_front();
        }
        const double x = f(i, c);
        if (e->last_sound == at) {  // sound: faded in and out at the record's ends only
          const double g = end_fade(at, final);
          if (g == 1) continue;
          f(i, c) = x * g;
        } else {
          Eigen::Index d = at - e->last_sound;
          if (!e->next_sound.empty()) d = std::min(d, e->next_sound.front() - at);
          f(i, c) = std::isfinite(x) ? x * fade(d, taper) : 0.0;
        }
        e->restore.push_back({at, x});  // what the output's input channel gets back
      }
    }
    released_ += n;
    return f;
  }

  // A record's ends faded in and out over min(taper, extent) samples, rising as a raised
  // cosine: a pass cut from a run starts and stops on the full signal, and the step, through a
  // response that grows as 1/w^2 below the band, leaks into the samples beyond the extent (3 s
  // pieces of the study's test journeys, double integration: the error over their valid
  // samples 2.99 times the whole journey's at the same samples, 1.18 times faded). The faded
  // samples lie inside the extent: they are never valid.
  double end_fade(Eigen::Index at, bool final) const {
    double g = 1;
    const Eigen::Index in = std::min(gate_taper_, extent_.before);
    if (at < in)
      g *= 0.5 * (1 - std::cos(std::numbers::pi * static_cast<double>(at + 1) /
                               static_cast<double>(in + 1)));
    const Eigen::Index out = std::min(gate_taper_, extent_.after), left = seen_ - 1 - at;
    if (final && left < out)
      g *= 0.5 * (1 - std::cos(std::numbers::pi * static_cast<double>(left + 1) /
                               static_cast<double>(out + 1)));
    return g;
  }

  // The estimator's output frames, queued until their companions are known.
  void take(Frames out) {
    if (out.rows() == 0) return;
    for (auto& e : estimates_)
      if (e->estimate_power)
        e->estimate_features.push(to_frames(e->estimate_power->push(out.col(e->at.output))));
    outputs_.push(std::move(out));
  }

  Frames emit(bool final) {
    Eigen::Index n = outputs_.size();
    for (auto& e : estimates_) {
      if (e->input_power) n = std::min(n, e->input_features.size());
      if (e->estimate_power) n = std::min(n, e->estimate_features.size());
    }
    // Output j needs the input up to j + after (known flaws) unless the input has ended.
    if (!final) n = std::min(n, std::max<Eigen::Index>(0, seen_ - extent_.after - next_));
    // A block at a time: the estimator's bursts (a zero-phase filter's block) are handed on by
    // the driver's drain(), not copied whole.
    n = std::min(n, kBlockFrames);
    if (n == 0) return Frames(0, out_channels_);
    Frames f(n, out_channels_);
    f.leftCols(inner_channels_) = outputs_.pop(n, inner_channels_);
    // The input channels pass through as they came, not as the estimator was given them: the
    // samples the gate changed get their values back (kept sparse: a lag of millions of frames
    // holds no second copy of the input).
    for (auto& e : estimates_) {
      const Derived& d = e->at;
      const bool shown = d.output != d.input && d.input < inner_channels_;
      while (!e->restore.empty() && e->restore.front().first < next_ + n) {
        if (shown) f(e->restore.front().first - next_, d.input) = e->restore.front().second;
        e->restore.pop_front();
      }
    }
    int col = inner_channels_;
    for (auto& e : estimates_) {
      for (Eigen::Index i = 0; i < n; ++i) {
        const Eigen::Index j = next_ + i;
        const bool inside = j - extent_.before >= 0 && j + extent_.after < seen_;
        f(i, col) = inside && !e->flaws.any(j - extent_.before, j + extent_.after) ? 1.0 : 0.0;
      }
      ++col;
      if (!model_) continue;
      const Frames pin = e->input_power ? e->input_features.pop(n, e->input_k.size()) : Frames();
      const Frames pest =
          e->estimate_power ? e->estimate_features.pop(n, e->estimate_k.size()) : Frames();
      Eigen::VectorXd p(static_cast<Eigen::Index>(model_->features.size()));
      for (Eigen::Index i = 0; i < n; ++i) {
        for (std::size_t k = 0; k < e->input_k.size(); ++k)
          p(e->input_k[k]) = pin(i, static_cast<Eigen::Index>(k));
        for (std::size_t k = 0; k < e->estimate_k.size(); ++k)
          p(e->estimate_k[k]) = pest(i, static_cast<Eigen::Index>(k));
        f(i, col) = model_->sd(p);
      }
      ++col;
    }
    next_ += n;
    return f;
  }

  std::unique_ptr<Stage> inner_;
  Method method_;
  TrustOptions o_;
  Extent extent_;
  std::optional<SdModel> model_;
  std::optional<int> speed_;
  bool own_sd_ = false;  // the estimator writes NAME_sd itself
  std::vector<std::unique_ptr<Estimate>> estimates_;
  stage::FrameQueue outputs_, held_;
  Eigen::Index released_ = 0, gate_taper_ = 1;
  int in_channels_ = 0, inner_channels_ = 0, out_channels_ = 0;
  Eigen::Index seen_ = 0, next_ = 0;
  bool final_ = false;
};

}  // namespace

std::unique_ptr<stage::Stage> with_trust(std::unique_ptr<stage::Stage> estimator, Method method,
                                         const TrustOptions& o) {
  o.validate();
  if (o.none) return estimator;
  return std::make_unique<TrustStage>(std::move(estimator), std::move(method), o);
}

}  // namespace rtw::trust
