// rtw-info: the header and per-channel statistics of streams.
#include "rtw/cli/cli.hpp"
#include "rtw/stats/summary.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-info [--json] [FILE...]\n"
    "Prints the header of each stream (standard input without FILE) and, per channel, count,\n"
    "min, max, mean, RMS and the number of non-finite values.\n";

struct Options {
  bool json = false;
  std::vector<std::string> files;
  void register_on(rtw::cli::Parser& p) {
    p.flag("json", &json, "print one JSON object per stream, one per line");
    p.positional(&files, "FILE");
  }
};

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-info", kUsage, argc, argv);
  Options o;
  o.register_on(tool.parser());
  return tool.run([&] {
    if (o.files.empty()) o.files.push_back("-");
    rtw::Output out("-");
    for (const auto& file : o.files) {
      rtw::Input in(file);
      rtw::StreamReader reader(in, {.allow_nonfinite = true});
      auto summary = rtw::summarize(reader);
      out.write(o.json ? rtw::summary_json(summary) : rtw::summary_text(summary));
    }
    out.commit();
  });
}
