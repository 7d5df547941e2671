// rtw-resample: rational rate change (scipy.signal.resample_poly), and time <-> space mapping.
#include "rtw/cli/cli.hpp"
#include "rtw/dsp/stages.hpp"
#include "rtw/error.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-resample --rate R [--window-beta B] [--half-length N] [--position NAME]\n"
    "                    [-i IN] [-o OUT]\n"
    "       rtw-resample --to-space --position NAME [--spacing S] [--interp linear|cubic]\n"
    "                    [--drop-reversals] [-i IN] [-o OUT]\n"
    "       rtw-resample --to-time --position NAME --reference FILE [--interp linear|cubic]\n"
    "                    [--fill V] [-i IN] [-o OUT]\n"
    "--rate: changes the sample rate by the reduced factor up/down of the two rates with a\n"
    "polyphase FIR, equal to scipy.signal.resample_poly(x, up, down) (Kaiser beta 5, half length\n"
    "10 max(up, down)); up and down are at most 100000. The position channel (position, or\n"
    "--position NAME) is interpolated linearly instead, so that positions stay monotone.\n"
    "--to-space: interpolates every other channel at the grid k * S (S: --spacing) of the\n"
    "position channel (m); standstill samples are dropped, a reversal is an error.\n"
    "--to-time: samples this space-domain stream at the positions of every frame of FILE.\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-resample", kUsage, argc, argv);
  rtw::dsp::RateOptions rate;
  rtw::dsp::DomainOptions domain;
  bool to_space = false, to_time = false;
  rtw::stage::Pipe pipe;
  rtw::cli::Parser& p = tool.parser();
  rate.register_on(p);
  p.flag("to-space", &to_space, "map a time-domain stream onto a uniform distance grid");
  p.flag("to-time", &to_time, "sample a space-domain stream at the positions of --reference");
  domain.register_on(p);
  p.input(&pipe.input);
  p.output(&pipe.output);
  return tool.run([&] {
    if ((rate.rate != 0) + to_space + to_time != 1)
      throw rtw::UsageError("give exactly one of --rate, --to-space, --to-time");
    if (to_time && domain.reference == "-" && pipe.input == "-")
      throw rtw::UsageError("only one of the input and --reference can be standard input");
    rate.position = domain.position;  // --rate interpolates the position channel
    pipe.history = tool.command_line();
    auto stage = rate.rate != 0 ? rtw::dsp::rate_stage(rate)
                 : to_space     ? rtw::dsp::to_space_stage(domain)
                                : rtw::dsp::to_time_stage(domain);
    rtw::stage::run(*stage, pipe);
  });
}
