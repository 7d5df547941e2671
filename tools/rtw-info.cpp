// rtw-info: the header and per-channel statistics of streams.
#include "rtw/cli/cli.hpp"
#include "rtw/stats/summary.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-info [--json] [FILE...]\n"
    "Prints the header of each stream (standard input without FILE) and, per channel, count,\n"
    "min, max, mean, RMS and the number of non-finite values.\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-info", kUsage, argc, argv);
  rtw::InfoOptions o;
  o.register_on(tool.parser());
  return tool.run([&] {
    rtw::Output out("-");
    rtw::info(o, out);
    out.commit();
  });
}
