// rtw-align: the trolley-measured reference profile onto the ABA time axis by cross-correlation.
#include <iostream>
#include <optional>

#include "rtw/align/align.hpp"
#include "rtw/cli/cli.hpp"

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
    rtw::align::SegmentsReport report;
    // Made first: it checks the options before any file is opened.
    const auto stage = rtw::align::align_stage(o.references, o.align, report);
    std::optional<rtw::Output> report_file;  // opened first: a bad path fails before the work
    if (!o.report.empty()) report_file.emplace(o.report);
    pipe.history = tool.command_line();
    rtw::stage::run(*stage, pipe);
    // Named as rtw::Input names it; its name() would need the input opened a second time, which
    // blocks on a FIFO.
    const std::string source = pipe.input == "-" ? "stdin" : pipe.input;
    for (const auto& w : report.warnings(source)) std::cerr << "rtw-align: warning: " << w << "\n";
    if (report_file) {
      report_file->write(report.json());
      report_file->commit();
    }
  });
}
