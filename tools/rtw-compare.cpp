// rtw-compare: error measures between the channels of two streams.
#include "rtw/cli/cli.hpp"
#include "rtw/stats/summary.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-compare A B [--channel NAME | --channels NAME_A NAME_B] [--within C] [--json]\n"
    "Prints RMSE, MAE, max abs error, correlation coefficient and the RMS of each (A - B, B the\n"
    "reference) over the span both streams cover (and stream C too, with --within). Without a\n"
    "channel option it compares the channels of the same name in both, or the only channel of\n"
    "each. Where a compared channel has a NAME_valid companion, only the samples valid in both\n"
    "are scored, and the valid fraction is printed.\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-compare", kUsage, argc, argv);
  rtw::CompareOptions o;
  o.register_on(tool.parser());
  return tool.run([&] {
    const std::string text = rtw::compare(o);
    rtw::Output out("-");
    out.write(text);
    out.commit();
  });
}
