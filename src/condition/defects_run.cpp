// rtw-defects(1) over its files: the options it is told about them, each journey read block by
// block, fused, the CSV and the marks written (rtw/condition/defects.hpp, run_defects).
#include <algorithm>
#include <memory>

#include "rtw/cli/cli.hpp"
#include "rtw/condition/defects.hpp"
#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::condition {
namespace {

std::string source_name(const std::string& path) {
  return path == "-" ? "stdin" : path;
}

}  // namespace

void DefectsRun::register_on(cli::Parser& p) {
  p.option("marks", &marks, "OUT.rtw",
           "also write the journey with defect_left/defect_right channels (one JOURNEY only)");
  p.output(&output);
  p.positional(&journeys, "JOURNEY");
}

std::vector<std::string> DefectsRun::inputs() const {
  return journeys.empty() ? std::vector<std::string>{"-"} : journeys;
}

void DefectsRun::validate() const {
  const auto in = inputs();
  if (std::count(in.begin(), in.end(), "-") > 1)
    throw UsageError("standard input can be read only once");
  if (!marks.empty() && in.size() != 1) throw UsageError("--marks needs exactly one JOURNEY");
}

void run_defects(const DefectsRun& run, const DefectsOptions& o) {
  run.validate();
  o.validate();
  // Each journey read block by block (memory independent of its length, docs/condition.md); with
  // --marks from standard input its frames are kept in a temporary file to be read again.
  const auto journeys = run.inputs();
  std::vector<JourneyDefects> found;
  std::unique_ptr<SpillFile> kept;
  Header first;
  for (const auto& path : journeys) {
    Input in(path);
    StreamReader reader(in);
    if (!run.marks.empty() && path == "-")  // (--marks takes one journey)
      kept = std::make_unique<SpillFile>(reader.header().channels());
    if (found.empty()) first = reader.header();
    found.push_back(with_source(reader.source(),
                                [&] { return find_defects_stream(reader, o, {}, kept.get()); }));
  }
  const auto defects = fuse(found, o.tolerance);
  if (!run.marks.empty())
    with_source(source_name(journeys[0]), [&] {
      write_marks(journeys[0], first, kept.get(), defects, o, run.history, run.marks);
    });
  Output out(run.output);
  out.write(defects_csv(defects));
  out.commit();
}

}  // namespace rtw::condition
