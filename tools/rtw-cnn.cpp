// rtw-cnn: runs a trained encoder-decoder (.rtwm) over a stream: ABA -> profile (--encode),
// profile -> ABA (--decode), or both with the physics reconstruction and trust channels.
#include "rtw/cli/cli.hpp"
#include "rtw/nn/infer.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-cnn --model M.rtwm --encode [--channel NAME] [--name NAME | --replace] < aba.rtw\n"
    "       rtw-cnn --model M.rtwm --decode [--channel NAME] [--name NAME | --replace] < prof.rtw\n"
    "       rtw-cnn --model M.rtwm --both [--channel NAME] [--trust-window S] < aba.rtw\n"
    "Runs the encoder (ABA -> profile), the decoder (profile -> aba_decoder) or both (ABA in:\n"
    "profile, aba_decoder, aba_physics, trust_decoder, trust_physics added), and the derived\n"
    "channel's trust companions (NAME_valid, NAME_sd with --sd-model; --no-trust: none).\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-cnn", kUsage, argc, argv);
  rtw::nn::CnnOptions o;
  rtw::stage::Pipe pipe;
  o.register_on(tool.parser());
  tool.parser().input(&pipe.input);
  tool.parser().output(&pipe.output);
  return tool.run([&] {
    const rtw::nn::RunOptions run = o.validated();
    const rtw::nn::Model model = rtw::nn::load_model(o.model);
    const auto stage = rtw::nn::cnn_stage(model, run, o.trust);
    pipe.history = tool.command_line();
    rtw::stage::run(*stage, pipe);
  });
}
