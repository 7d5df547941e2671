// rtw-align's report: the JSON of rtw-align(1) and the warnings it prints
// (rtw/align/align.hpp).
#include <algorithm>
#include <sstream>

#include "rtw/align/align.hpp"
#include "rtw/io/json.hpp"

namespace rtw::align {
namespace {

// The drift curve as rtw-align(1) documents it: every window, and the knots of the curve.
json::Object drift_json(const DriftResult& d) {
  json::Array windows;
  for (const auto& w : d.windows)
    windows.add(json::Object()
                    .add("distance_m", w.distance)
                    .add("shift_m", w.shift)
                    .add("peak", w.peak)
                    .add("confidence", w.confidence)
                    .add("accepted", w.accepted)
                    .add("reason", w.reason)
                    .add("fitted_m", w.fitted));
  json::Array values;
  for (double v : d.curve.values) values.add(v);
  return json::Object()
      .add("resolved", d.resolved)
      .add("reason", d.reason)
      .add("residual_rms_m", d.residual_rms)
      .add("curvature_per_m", d.curvature)
      .add("windows", windows)
      .add("curve", json::Object()
                        .add("start_m", d.curve.start)
                        .add("spacing_m", d.curve.spacing)
                        .add("values_m", values));
}

json::Object align_json(const AlignReport& r) {
  const PairReport& p0 = r.pairs.at(0);
  json::Object out;
  out.add("shift_m", r.shift_m)
      .add("peak", p0.shift.peak)
      .add("confidence", p0.shift.confidence)
      .add("next_peak", p0.shift.next_peak)
      .add("overlap_start_m", r.overlap_start)
      .add("overlap_end_m", r.overlap_end)
      .add("overlap_start_s", r.time_start)
      .add("overlap_end_s", r.time_end)
      .add("low_confidence", r.low_confidence)
      .add("mode", r.mode);
  // Only when the reference does not match, so that a good alignment's report is as it was.
  if (!r.reference_match.empty())
    out.add("reference_match", r.reference_match).add("reversed_peak", r.reversed_peak);
  json::Array phase_delay;
  for (std::size_t i = 0; i < r.phase_delay.frequency.size(); ++i)
    phase_delay.add(json::Object()
                        .add("frequency_hz", r.phase_delay.frequency[i])
                        .add("delay_s", r.phase_delay.delay[i]));
  json::Array warnings;
  for (const auto& w : r.warnings) warnings.add(w);
  json::Array glitches;
  for (const auto& g : r.glitches)
    glitches.add(
        json::Object().add("sample", g.sample).add("time_s", g.time).add("position_m", g.position));
  json::Array pairs;
  for (std::size_t i = 0; i < r.pairs.size(); ++i) {
    const auto& p = r.pairs[i];
    json::Object pair;
    pair.add("channel", p.channel)
        .add("ref_channel", p.ref_channel)
        .add("out_name", p.out_name)
        .add("shift_m", p.shift_m)
        .add("peak", p.shift.peak)
        .add("confidence", p.shift.confidence);
    // A pair's own curve only where it differs from the first's (per_channel).
    if (i > 0 && p.drift.windows.size() != p0.drift.windows.size())
      pair.add("drift", drift_json(p.drift));
    pairs.add(pair);
  }
  return out.add("delay_s", r.delay)
      .add("phase_delay", phase_delay)
      .add("sleeper_spacing_m", r.sleepers)
      .add("correction_rms_m", r.correction_rms)
      .add("correction_p2p_m", r.correction_p2p)
      .add("windows", p0.drift.windows.size())
      .add("windows_rejected", p0.drift.rejected)
      .add("warnings", warnings)
      .add("position_glitches", r.glitch_count)
      .add("glitches", glitches)
      .add("frames_outside_reference", r.frames_outside)
      .add("frames_reversed", r.frames_reversed)
      .add("drift", drift_json(p0.drift))
      .add("pairs", pairs);
}

json::Object pass_json(const SegmentPass& p) {
  json::Object out;
  out.add("reference", p.reference).add("status", p.status);
  if (p.status != "not passed")
    out.add("frame_first", p.frame_first)
        .add("frame_last", p.frame_last)
        .add("time_first_s", p.time_first)
        .add("time_last_s", p.time_last)
        .add("written", p.written);
  if (p.status == "failed") out.add("error", p.error);
  if (p.status == "aligned") out.add("report", align_json(p.align));
  return out;
}

}  // namespace

std::string AlignReport::json() const {
  return align_json(*this).str() + "\n";
}

std::string SegmentsReport::json() const {
  const auto first = std::find_if(passes.begin(), passes.end(),
                                  [](const SegmentPass& p) { return p.status == "aligned"; });
  std::size_t aligned = 0, not_passed = 0;
  json::Array segments;
  for (const auto& p : passes) {
    aligned += p.status == "aligned", not_passed += p.status == "not passed";
    segments.add(pass_json(p));
  }
  // One reference: its first pass's report, the segments added to it.
  json::Object out =
      references == 1 && first != passes.end() ? align_json(first->align) : json::Object();
  return out.add("references", references)
             .add("passes_aligned", aligned)
             .add("passes_failed", passes.size() - aligned - not_passed)
             .add("references_not_passed", not_passed)
             .add("segments", segments)
             .str() +
         "\n";
}

std::vector<std::string> SegmentsReport::warnings(const std::string& source) const {
  std::vector<std::string> out;
  for (const auto& pass : passes) {
    // One reference: its warnings as ever; several: each named by its segment and time.
    const std::string where =
        source + ": " +
        (references == 1 && pass.written
             ? ""
             : pass.reference + " (pass at " + format_number(pass.time_first) + " s): ");
    if (pass.status == "not passed") {
      out.push_back(source + ": " + pass.reference + ": the recording does not pass this segment");
      continue;
    }
    if (pass.status == "failed") {
      out.push_back(where + "not aligned: " + pass.error);
      continue;
    }
    for (const auto& w : pass.align.warnings) out.push_back(where + w);
    const AlignReport& r = pass.align;
    const double confidence = r.pairs[0].shift.confidence;
    // (A reference that does not match has said so in its own warning.)
    if (r.low_confidence && (r.reference_match.empty() || confidence < kLowConfidence)) {
      std::ostringstream line;  // the stream's 6 digits, as rtw-align has always printed them
      line << where << "low confidence in the shift (" << confidence << " < " << kLowConfidence
           << ")";
      out.push_back(line.str());
    }
  }
  return out;
}

}  // namespace rtw::align
