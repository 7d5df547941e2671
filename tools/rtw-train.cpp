// rtw-train: trains the physics-informed encoder-decoder CNN (paper section 3.3) on aligned
// ABA + profile streams and writes an .rtwm model.
#include <cstdio>
#include <memory>

#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/nn/train.hpp"
#include "rtw/stream/stream.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-train --train FILE [--train FILE...] --val FILE [--val FILE...]\n"
    "                 [--input aba_right] [--target profile_right] [options] -o model.rtwm\n"
    "Trains the encoder (ABA -> profile) and decoder (profile -> ABA) CNNs together by the loss\n"
    "of equation (9): |u_hat-u|^2 + lambda*beta*|a_d-a|^2 + lambda*(1-beta)*|a_ph-a|^2.\n";

struct Options {
  std::vector<std::string> train, val;
  std::string input = "aba_right", target = "profile_right", output = "-", log;
  std::string encoder = rtw::nn::kDefaultArch, decoder = rtw::nn::kDefaultArch;
  std::string activation = "tanh";
  double lambda = 1, beta = 0.5, lr = 1e-3;
  int window = 2048, batch = 32, epochs = 100, patience = 10, seed = 1, threads = 1;
  bool no_physics = false, quiet = false;

  void register_on(rtw::cli::Parser& p) {
    p.option("train", &train, "FILE", "training stream (repeatable)");
    p.option("val", &val, "FILE", "validation stream (repeatable)");
    p.option("input", &input, "NAME", "ABA channel (default aba_right)");
    p.option("target", &target, "NAME", "profile channel (default profile_right)");
    p.option("lambda", &lambda, "L", "weight of the ABA terms (default 1)");
    p.option("beta", &beta, "B",
             "share of the decoder term in the ABA terms, 0..1 (default 0.5; 1 removes the "
             "physics term, 0 the decoder term)");
    p.flag("no-physics", &no_physics, "remove the physics term from the loss");
    p.option("window", &window, "N", "samples per training window (default 2048)");
    p.option("batch", &batch, "N", "windows per batch (default 32)");
    p.option("epochs", &epochs, "N", "maximum number of epochs (default 100)");
    p.option("lr", &lr, "R", "Adam learning rate (default 1e-3)");
    p.option("patience", &patience, "P",
             "stop after P epochs without a better validation loss; 0 never (default 10)");
    p.option("seed", &seed, "S", "random seed of weights and windows (default 1)");
    p.option("threads", &threads, "T", "threads (default 1)");
    p.option("encoder", &encoder, "ARCH",
             std::string("encoder layers CHANNELS:KERNEL:DILATION,... (default ") +
                 rtw::nn::kDefaultArch + ")");
    p.option("decoder", &decoder, "ARCH", "decoder layers (default as the encoder's default)");
    p.option("activation", &activation, "tanh|relu|elu|gelu", "hidden activation (default tanh)");
    p.option("log", &log, "FILE", "CSV of the losses, one line per epoch");
    p.flag("quiet", &quiet, "no progress on stderr");
    p.output(&output);
  }
};

std::vector<rtw::nn::LayerSpec> arch(const std::string& option, const std::string& text) {
  try {
    return rtw::nn::parse_arch(text);
  } catch (const std::invalid_argument& e) {
    throw rtw::UsageError(option + ": " + e.what());
  }
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-train", kUsage, argc, argv);
  Options o;
  o.register_on(tool.parser());
  return tool.run([&] {
    if (o.train.empty()) throw rtw::UsageError("give at least one --train FILE");
    if (o.val.empty()) throw rtw::UsageError("give at least one --val FILE");
    if (!(o.lambda >= 0)) throw rtw::UsageError("--lambda must be >= 0");
    if (!(o.beta >= 0 && o.beta <= 1)) throw rtw::UsageError("--beta must be from 0 to 1");
    if (!(o.lr > 0)) throw rtw::UsageError("--lr must be positive");
    if (o.window < 16) throw rtw::UsageError("--window must be at least 16");
    if (o.batch < 1) throw rtw::UsageError("--batch must be at least 1");
    if (o.epochs < 1) throw rtw::UsageError("--epochs must be at least 1");
    if (o.patience < 0) throw rtw::UsageError("--patience must be >= 0");
    if (o.seed < 0) throw rtw::UsageError("--seed must be >= 0");
    if (o.threads < 1 || o.threads > 256) throw rtw::UsageError("--threads must be from 1 to 256");
    rtw::nn::Activation act;
    try {
      act = rtw::nn::parse_activation(o.activation);
    } catch (const std::invalid_argument& e) {
      throw rtw::UsageError(std::string("--activation: ") + e.what());
    }
    rtw::nn::Model model =
        rtw::nn::Model::make(arch("--encoder", o.encoder), arch("--decoder", o.decoder), act);
    model.input_name = o.input;
    model.target_name = o.target;
    model.lambda = o.lambda;
    model.beta = o.beta;
    model.physics = !o.no_physics;
    model.info.emplace_back("command", tool.command_line());

    auto train_set = rtw::nn::read_training_set(o.train, o.input, o.target);
    auto val_set = rtw::nn::read_training_set(o.val, o.input, o.target);
    if (std::abs(val_set.rate - train_set.rate) > 1e-9 * train_set.rate)
      throw rtw::DataError(val_set.recordings.front().source,
                           "rate " + rtw::format_number(val_set.rate) + " differs from " +
                               rtw::format_number(train_set.rate) + " of the training data");

    rtw::Output out(o.output);
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> log(nullptr, std::fclose);
    if (!o.log.empty()) {
      log.reset(std::fopen(o.log.c_str(), "w"));
      if (!log) throw rtw::DataError(o.log, "cannot write the log");
      std::fprintf(log.get(),
                   "epoch,train_loss,train_profile,train_decoder,train_physics,val_loss,"
                   "val_profile,val_decoder,val_physics,seconds,best\n");
    }
    const bool progress = !o.quiet && rtw::cli::stderr_is_terminal();
    rtw::nn::TrainOptions to;
    to.window = o.window;
    to.batch = o.batch;
    to.epochs = o.epochs;
    to.patience = o.patience;
    to.threads = o.threads;
    to.lr = o.lr;
    to.seed = static_cast<std::uint64_t>(o.seed);
    rtw::nn::train(model, train_set, val_set, to, [&](const rtw::nn::EpochReport& r) {
      if (progress)
        std::fprintf(stderr,
                     "epoch %3d/%d  train %-10s (u %s, a_d %s, a_ph %s)  val %-10s (u %s, a_d %s, "
                     "a_ph %s)  %.2f s%s\n",
                     r.epoch, o.epochs, fmt(r.train.total).c_str(), fmt(r.train.profile).c_str(),
                     fmt(r.train.decoder).c_str(), fmt(r.train.physics).c_str(),
                     fmt(r.val.total).c_str(), fmt(r.val.profile).c_str(),
                     fmt(r.val.decoder).c_str(), fmt(r.val.physics).c_str(), r.seconds,
                     r.best ? "  *" : "");
      if (log) {
        std::fprintf(
            log.get(), "%d,%s,%s,%s,%s,%s,%s,%s,%s,%.3f,%d\n", r.epoch,
            rtw::format_number(r.train.total).c_str(), rtw::format_number(r.train.profile).c_str(),
            rtw::format_number(r.train.decoder).c_str(),
            rtw::format_number(r.train.physics).c_str(), rtw::format_number(r.val.total).c_str(),
            rtw::format_number(r.val.profile).c_str(), rtw::format_number(r.val.decoder).c_str(),
            rtw::format_number(r.val.physics).c_str(), r.seconds, r.best ? 1 : 0);
        std::fflush(log.get());
      }
    });
    out.write(rtw::nn::serialize_model(model));
    out.commit();
  });
}
