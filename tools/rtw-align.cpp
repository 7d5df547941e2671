// rtw-align: the trolley-measured reference profile onto the ABA time axis by cross-correlation.
#include <iostream>
#include <optional>

#include "rtw/align/align.hpp"
#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-align --reference REF... [--channel ABA]... [--ref-channel NAME]... [options]\n"
    "                 < aba.rtw > aligned.rtw\n"
    "Estimates the vehicle's position error against the reference profile by cross-correlating\n"
    "the double-integrated ABA with the reference on the reference's distance grid: one shift,\n"
    "then (unless --rigid) a smooth drift curve through windowed local shifts. Adds the\n"
    "reference, sampled at every ABA frame's corrected position and band-passed like the ABA,\n"
    "as new channels, trimmed to the span where both exist. With several --reference segments\n"
    "(or --all-frames) every frame is written, the added channels NaN outside each segment\n"
    "passed; the recording streams through, holding only the frames of the segment passed.\n";

struct Options {
  std::vector<std::string> references;
  std::string report;
  rtw::align::AlignOptions align;
  void register_on(rtw::cli::Parser& p) {
    p.option("reference", &references, "REF",
             "a surveyed segment's reference profile (space domain); repeat for each segment, "
             "required");
    align.register_on(p);
    p.option("report", &report, "FILE", "write each segment's shift, drift and confidence as JSON");
  }
  void validate() const {
    if (references.empty()) throw rtw::UsageError("--reference REF is required");
    rtw::align::validate(align);  // before any input is read
  }
};

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-align", kUsage, argc, argv);
  Options o;
  rtw::stage::Pipe pipe;
  o.register_on(tool.parser());
  tool.parser().input(&pipe.input);
  tool.parser().output(&pipe.output);
  return tool.run([&] {
    o.validate();
    rtw::align::SegmentsReport report;
    std::optional<rtw::Output> report_file;  // opened first: a bad path fails before the work
    if (!o.report.empty()) report_file.emplace(o.report);
    pipe.history = tool.command_line();
    rtw::stage::run(*rtw::align::align_stage(o.references, o.align, report), pipe);
    const std::string source = pipe.input == "-" ? "stdin" : pipe.input;
    const bool one = o.references.size() == 1;
    for (const auto& pass : report.passes) {
      // One reference: its warnings as ever; several: each named by its segment and time.
      const std::string where =
          source + ": " +
          (one && pass.written
               ? ""
               : pass.reference + " (pass at " + rtw::format_number(pass.time_first) + " s): ");
      if (pass.status == "not passed") {
        std::cerr << "rtw-align: warning: " << source << ": " << pass.reference
                  << ": the recording does not pass this segment\n";
        continue;
      }
      if (pass.status == "failed") {
        std::cerr << "rtw-align: warning: " << where << "not aligned: " << pass.error << "\n";
        continue;
      }
      for (const auto& w : pass.align.warnings)
        std::cerr << "rtw-align: warning: " << where << w << "\n";
      if (pass.align.low_confidence)
        std::cerr << "rtw-align: warning: " << where << "low confidence in the shift ("
                  << pass.align.pairs[0].shift.confidence << " < " << rtw::align::kLowConfidence
                  << ")\n";
    }
    if (report_file) {
      report_file->write(report.json());
      report_file->commit();
    }
  });
}
