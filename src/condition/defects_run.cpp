// rtw-defects(1) over its files: each journey block by block or whole, fused, the CSV and the
// marks written (rtw/condition/defects.hpp, run_defects).
#include <memory>

#include "rtw/condition/defects.hpp"
#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::condition {
namespace {

std::string source_name(const std::string& path) {
  return path == "-" ? "stdin" : path;
}

void write_csv(const std::string& output, const std::vector<Detection>& defects) {
  Output out(output);
  out.write(defects_csv(defects));
  out.commit();
}

// The reference route: every journey in memory.
void run_whole(const DefectsRun& run, const DefectsOptions& o) {
  std::vector<JourneyDefects> found;
  Signal first;
  for (const auto& path : run.journeys) {
    Signal s = read_signal(path);
    found.push_back(with_source(source_name(path), [&] { return find_defects(s, o); }));
    if (!run.marks.empty() && found.size() == 1) first = std::move(s);
  }
  const auto defects = fuse(found, o.tolerance);
  if (!run.marks.empty()) {
    Signal m = with_marks(first, defects, o);
    m.header.add_history(run.history);
    Output mo(run.marks);
    StreamWriter(mo, m.header).write(m.frames);
    mo.commit();
  }
  write_csv(run.output, defects);
}

}  // namespace

void run_defects(const DefectsRun& run, const DefectsOptions& o) {
  if (run.whole) return run_whole(run, o);
  // Each journey read block by block (memory independent of its length, docs/condition.md); with
  // --marks from standard input its frames are kept in a temporary file to be read again.
  std::vector<JourneyDefects> found;
  std::unique_ptr<SpillFile> kept;
  Header first;
  for (const auto& path : run.journeys) {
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
    with_source(source_name(run.journeys[0]), [&] {
      write_marks(run.journeys[0], first, kept.get(), defects, o, run.history, run.marks);
    });
  write_csv(run.output, defects);
}

}  // namespace rtw::condition
