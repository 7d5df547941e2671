// rtw-wiener fit and apply (rtw/wiener/stages.hpp).
#include "rtw/wiener/stages.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <optional>

#include "rtw/cli/cli.hpp"
#include "rtw/dsp/fir.hpp"
#include "rtw/error.hpp"

namespace rtw::wiener {

void FitOptions::register_on(cli::Parser& p) {
  p.files("train", &train, "FILE", "training streams holding both channels (repeatable)");
  p.option("input", &input, "CH", "the input channel x");
  p.option("target", &target, "CH", "the target channel y, estimated as H x");
  p.option("segment", &segment, "S", "Welch segment in seconds (metres in space)");
  p.option("overlap", &overlap, "F", "overlap of consecutive segments, a fraction");
  p.option("min-coherence", &regularisation.min_coherence, "C",
           "zero the response where the coherence is below C");
  p.flag("no-shrink", &no_shrink, "no shrinkage of low-coherence bins (plain S_xy/S_xx)");
}

void FitOptions::validate() const {
  if (train.empty()) throw UsageError("fit needs --train FILE...");
  if (input.empty() || target.empty()) throw UsageError("fit needs --input CH and --target CH");
  if (!(segment > 0)) throw UsageError("--segment must be positive");
  if (!(overlap >= 0 && overlap < 1)) throw UsageError("--overlap must be 0 <= F < 1");
  if (!(regularisation.min_coherence >= 0 && regularisation.min_coherence <= 1))
    throw UsageError("--min-coherence must be 0..1");
}

int segment_samples(double segment, double rate) {
  const double n = 2 * std::round(segment * rate / 2);
  if (!(n >= 8) || n > (1 << 26))
    throw UsageError("--segment " + format_number(segment) + " gives " + format_number(n) +
                     " samples at rate " + format_number(rate) + " (8 .. 2^26 wanted)");
  return static_cast<int>(n);
}

namespace {

// "2.8 s" or "2.8 m": a length of `samples` at `rate` in the stream's axis unit.
std::string length_text(Eigen::Index samples, double rate, Domain d) {
  return format_number(static_cast<double>(samples) / rate) + (d == Domain::time ? " s" : " m");
}

}  // namespace

Response fit_streams(const FitOptions& o, const std::string& history) {
  o.validate();
  std::optional<CrossSpectra> spectra;
  Response shape;
  // The streams shorter than the segment, whole (each is less than a segment), for the rule in
  // rtw-wiener(1): they are added once every stream has been seen.
  std::vector<std::pair<std::string, CrossSpectra::Pair>> shorts;
  for (const auto& path : o.train) {
    Input in(path);
    StreamReader reader(in);
    with_source(path, [&] {
      const Header& h = reader.header();
      const int x = h.channel_index(o.input), y = h.channel_index(o.target);
      if (!spectra) {
        WelchOptions w;
        w.segment = segment_samples(o.segment, h.rate());
        w.overlap = static_cast<int>(std::floor(o.overlap * w.segment));
        spectra.emplace(w, h.rate());
        shape.domain = h.domain();
        shape.input = h.names()[x];
        shape.input_unit = h.units()[x];
        shape.target = h.names()[y];
        shape.target_unit = h.units()[y];
      } else {
        if (h.rate() != spectra->rate() || h.domain() != shape.domain)
          throw DataError("rate or domain differs from the first training stream's");
        if (h.units()[x] != shape.input_unit || h.units()[y] != shape.target_unit)
          throw DataError("units differ from the first training stream's");
      }
      // Block by block: memory is a segment and a block, whatever the stream's length.
      Frames block;
      while (reader.read(block) > 0) spectra->push(block.col(x), block.col(y));
      if (auto p = spectra->end_signal_keep_short()) shorts.emplace_back(in.name(), std::move(*p));
    });
  }
  const double rate = spectra->rate();
  const Domain d = shape.domain;
  if (spectra->segments() == 0) {
    // Every stream is shorter than the segment: the segment shrinks to the longest stream's
    // length (even), the finest resolution the data hold; that stream is one whole segment.
    Eigen::Index longest = 0;
    for (const auto& s : shorts) longest = std::max(longest, s.second.x.size());
    const int n = static_cast<int>(longest - longest % 2);
    if (n < 8)
      throw DataError(shorts.front().first,
                      "every training stream is shorter than 8 samples: nothing to fit");
    WelchOptions w;
    w.segment = n;
    w.overlap = static_cast<int>(std::floor(o.overlap * n));
    std::cerr << "rtw-wiener: warning: every training stream is shorter than the "
              << length_text(spectra->options().segment, rate, d)
              << " segment: the segment shrinks to the longest stream's, "
              << length_text(n, rate, d) << " (" << n << " samples), a resolution of "
              << std::setprecision(6) << rate / n << (d == Domain::time ? " Hz" : " cycles/m")
              << "\n";
    spectra.emplace(w, rate);
  }
  const int n = spectra->options().segment;
  std::vector<std::string> padded, skipped;
  for (auto& [name, p] : shorts) {
    const Eigen::Index m = p.x.size();
    if (m >= n) {
      spectra->add(p.x, p.y);  // the longest (one sample over an even segment at most)
    } else if (m >= CrossSpectra::kMinShortFraction * n) {
      spectra->add_short(p.x, p.y);
      padded.push_back(name + " (" + length_text(m, rate, d) + ")");
    } else {
      skipped.push_back(name + " (" + length_text(m, rate, d) + ")");
    }
  }
  auto list = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& e : v) s += (s.empty() ? "" : ", ") + e;
    return s;
  };
  if (!padded.empty())
    std::cerr << "rtw-wiener: warning: shorter than the " << length_text(n, rate, d)
              << " segment, one zero-padded segment each (its own Hann window): " << list(padded)
              << "\n";
  if (!skipped.empty())
    std::cerr << "rtw-wiener: warning: shorter than half the " << length_text(n, rate, d)
              << " segment, skipped: " << list(skipped) << "\n";
  Regularisation r = o.regularisation;
  r.shrink = !o.no_shrink;
  Response out = fit(*spectra, r);
  out.domain = shape.domain;
  out.input = shape.input;
  out.input_unit = shape.input_unit;
  out.target = shape.target;
  out.target_unit = shape.target_unit;
  out.history.push_back(history);
  return out;
}

void ApplyOptions::register_on(cli::Parser& p) {
  p.option("response", &response, "FILE", "the response file (rtw-wiener(5))");
  p.option("channel", &channels, "NAME", "filter this channel (repeatable)",
           cli::Default::words("the response's input"));
  output.register_on(p, "filtered (NAME_wiener)");
}

void ApplyOptions::validate() const {
  if (response.empty()) throw UsageError("apply needs --response FILE");
  output.validate();
}

std::string applied_name(const std::string& name) {
  return name + "_wiener";
}

std::unique_ptr<stage::Stage> apply_stage(const ApplyOptions& o) {
  o.validate();
  auto r = std::make_shared<const Response>(read_response(o.response));
  stage::ChannelStage::Spec s;
  s.channels = o.channels.empty() ? std::vector<std::string>{r->input} : o.channels;
  s.output = o.output;
  s.derive = [r](const Header&, const stage::Channel& c) {
    return stage::Channel{applied_name(c.name), r->target_unit};
  };
  const std::string source = o.response;
  s.kernel = [r, source](const Header& in,
                         const std::vector<int>& cols) -> std::unique_ptr<stage::Kernel> {
    if (in.domain() != r->domain || in.rate() != r->rate)
      throw DataError(to_string(in.domain()) + " domain at rate " + format_number(in.rate()) +
                      ", but the response " + source + " is for the " + to_string(r->domain) +
                      " domain at rate " + format_number(r->rate));
    for (int c : cols)
      if (in.units()[c] != r->input_unit)
        throw DataError("channel '" + in.names()[c] + "' is in " + in.units()[c] +
                        ", but the response " + source + " takes " + r->input_unit);
    // Odd extension over the FIR's half-length: no transient from the step at either end.
    const int half = r->welch.segment / 2;
    return std::make_unique<dsp::OddExtension>(
        std::make_unique<dsp::OverlapSave>(centred_taps(*r), half, static_cast<int>(cols.size())),
        half);
  };
  return std::make_unique<stage::ChannelStage>(std::move(s));
}

}  // namespace rtw::wiener
