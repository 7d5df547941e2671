// rtw-convert: CSV or raw samples to an RTW stream, and back.
#include "rtw/cli/cli.hpp"
#include "rtw/convert/convert.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-convert --from csv (--rate R | --axis COLUMN) [options] < in.csv > out.rtw\n"
    "       rtw-convert --from raw --format f32|f64 --channels N --rate R < in.raw > out.rtw\n"
    "       rtw-convert --to csv [--axis NAME] < in.rtw > out.csv\n"
    "       rtw-convert --to raw [--format f32|f64] < in.rtw > out.raw\n"
    "Converts between RTW streams and CSV or headerless little-endian samples.\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-convert", kUsage, argc, argv);
  rtw::ConvertOptions o;
  o.register_on(tool.parser());
  return tool.run([&] { rtw::convert(o, tool.command_line()); });
}
