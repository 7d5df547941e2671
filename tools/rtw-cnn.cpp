// rtw-cnn: runs a trained encoder-decoder (.rtwm) over a stream: ABA -> profile (--encode),
// profile -> ABA (--decode), or both with the physics reconstruction and trust channels.
#include "rtw/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/nn/infer.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-cnn --model M.rtwm --encode [--channel NAME] [--name NAME | --replace] < aba.rtw\n"
    "       rtw-cnn --model M.rtwm --decode [--channel NAME] [--name NAME | --replace] < prof.rtw\n"
    "       rtw-cnn --model M.rtwm --both [--channel NAME] [--trust-window S] < aba.rtw\n"
    "Runs the encoder (ABA -> profile), the decoder (profile -> aba_decoder) or both (ABA in:\n"
    "profile, aba_decoder, aba_physics, trust_decoder, trust_physics added).\n";

struct Options {
  std::string model, channel, name, input = "-", output = "-";
  bool encode = false, decode = false, both = false, replace = false;
  int threads = 1;
  double trust_window = 0.5;
  void register_on(rtw::cli::Parser& p) {
    p.option("model", &model, "FILE", "the .rtwm model (rtw-train)");
    p.flag("encode", &encode, "ABA in, channel 'profile' out");
    p.flag("decode", &decode, "profile in, channel 'aba_decoder' out");
    p.flag("both", &both,
           "ABA in: profile, aba_decoder, aba_physics, trust_decoder, trust_physics out");
    p.option("channel", &channel, "NAME",
             "input channel (default: the channel the model was trained on)");
    p.option("name", &name, "NAME", "name of the output channel (--encode, --decode)");
    p.flag("replace", &replace, "the output replaces the input channel (--encode, --decode)");
    p.option("trust-window", &trust_window, "S",
             "seconds of the trailing RMS of the trust channels (default 0.5)");
    p.option("threads", &threads, "T", "threads (default 1)");
    p.input(&input);
    p.output(&output);
  }
};

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-cnn", kUsage, argc, argv);
  Options o;
  o.register_on(tool.parser());
  return tool.run([&] {
    if (o.model.empty()) throw rtw::UsageError("give --model FILE");
    if (o.encode + o.decode + o.both != 1)
      throw rtw::UsageError("give one of --encode, --decode or --both");
    if (o.both && (o.replace || !o.name.empty()))
      throw rtw::UsageError("--replace and --name go with --encode or --decode");
    if (o.replace && !o.name.empty()) throw rtw::UsageError("give --name or --replace, not both");
    if (!(o.trust_window > 0)) throw rtw::UsageError("--trust-window must be positive");
    if (o.threads < 1 || o.threads > 256) throw rtw::UsageError("--threads must be from 1 to 256");
    rtw::nn::RunOptions ro;
    ro.mode = o.encode   ? rtw::nn::Mode::encode
              : o.decode ? rtw::nn::Mode::decode
                         : rtw::nn::Mode::both;
    ro.channel = o.channel;
    ro.name = o.name;
    ro.replace = o.replace;
    ro.threads = o.threads;
    ro.trust_window = o.trust_window;
    const rtw::nn::Model model = rtw::nn::load_model(o.model);
    rtw::Input in(o.input);
    rtw::StreamReader reader(in);
    rtw::nn::Runner runner(model, reader.header(), reader.source(), ro);
    rtw::Header h = runner.header();
    h.add_history(tool.command_line());
    rtw::Output out(o.output);
    rtw::StreamWriter writer(out, h);
    rtw::Frames block;
    while (reader.read(block)) writer.write(runner.push(block));
    writer.write(runner.finish());
    out.commit();
  });
}
