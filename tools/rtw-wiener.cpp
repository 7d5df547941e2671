// rtw-wiener: the Wiener filter, a data-driven linear twin in either direction (fit, apply).
#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/wiener/stages.hpp"

namespace {

const char* kFit =
    "Usage: rtw-wiener fit --train FILE... --input CH --target CH [--segment S] [--overlap F]\n"
    "                      [--min-coherence C] [--no-shrink] [-o RESPONSE]\n";
const char* kApply =
    "Usage: rtw-wiener apply --response RESPONSE [--channel CH ...] [--name NAME | --replace]\n"
    "                        [-i IN] [-o OUT]\n";
const char* kDescription =
    "fit: the response H(f) = S_xy(f) / S_xx(f) from Welch cross-spectra (Hann window, --segment\n"
    "seconds, --overlap 0.5, mean removed per segment) of the input x and the target y over all\n"
    "training streams, shrunk where the coherence is low; written as a response file\n"
    "(rtw-wiener(5)). apply: the response on a stream by FFT overlap-save (non-causal, zero\n"
    "outside the signal); each result is appended as CH_wiener in the target's unit.\n";

}  // namespace

int main(int argc, char** argv) {
  namespace w = rtw::wiener;
  rtw::cli::Tool tool("rtw-wiener", std::string(kFit) + "       " + (kApply + 7) + kDescription,
                      argc, argv);
  w::FitOptions fit;
  w::ApplyOptions apply;
  rtw::stage::Pipe pipe;
  // fit reads --train FILE..., so it has no -i (its --input names a channel).
  tool.parser().subcommand("fit", std::string(kFit) + kDescription, [&](rtw::cli::Parser& p) {
    fit.register_on(p);
    p.output(&pipe.output);
  });
  tool.parser().subcommand("apply", std::string(kApply) + kDescription, [&](rtw::cli::Parser& p) {
    apply.register_on(p);
    p.input(&pipe.input);
    p.output(&pipe.output);
  });
  return tool.run([&] {
    if (tool.parser().command() == "fit") {
      fit.validate();
      const std::string text = w::serialize(w::fit_streams(fit, tool.command_line()));
      rtw::Output out(pipe.output);
      out.write(text);
      out.commit();
      return;
    }
    pipe.history = tool.command_line();
    rtw::stage::run(*w::apply_stage(apply), pipe);
  });
}
