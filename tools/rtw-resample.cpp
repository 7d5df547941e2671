// rtw-resample: rational rate change (scipy.signal.resample_poly), and time <-> space mapping.
#include <optional>

#include "rtw/cli.hpp"
#include "rtw/dsp/domain.hpp"
#include "rtw/dsp/resample.hpp"
#include "rtw/error.hpp"
#include "rtw/stream.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-resample --rate R [--window-beta B] [--half-length N] [-i IN] [-o OUT]\n"
    "       rtw-resample --to-space --position NAME [--spacing S] [--interp linear|cubic]\n"
    "                    [--drop-reversals] [-i IN] [-o OUT]\n"
    "       rtw-resample --to-time --position NAME --reference FILE [--interp linear|cubic]\n"
    "                    [--fill V] [-i IN] [-o OUT]\n"
    "--rate: changes the sample rate by the reduced factor up/down of the two rates with a\n"
    "polyphase FIR, equal to scipy.signal.resample_poly(x, up, down) (Kaiser beta 5, half length\n"
    "10 max(up, down)); up and down are at most 100000.\n"
    "--to-space: interpolates every other channel at the grid k * S (default 2 mm) of the\n"
    "position channel (m); standstill samples are dropped, a reversal is an error.\n"
    "--to-time: samples this space-domain stream at the positions of every frame of FILE.\n";

struct Options {
  std::string input = "-", output = "-", position, reference, interp = "linear";
  double rate = 0, beta = 5.0, spacing = 0.002;
  std::string fill;
  int half_length = -1, threads = 0;
  bool to_space = false, to_time = false, drop_reversals = false;
  void register_on(rtw::cli::Parser& p) {
    p.option("rate", &rate, "R", "new sample rate (per second or per metre)");
    p.option("window-beta", &beta, "B", "Kaiser window beta of the FIR (default 5)");
    p.option("half-length", &half_length, "N",
             "FIR taps each side of the centre (default 10 max(up, down))");
    p.flag("to-space", &to_space, "map a time-domain stream onto a uniform distance grid");
    p.flag("to-time", &to_time, "sample a space-domain stream at the positions of --reference");
    p.option("position", &position, "NAME", "the position channel (m)");
    p.option("spacing", &spacing, "S", "grid spacing in metres (default 0.002)");
    p.option("interp", &interp, "linear|cubic", "interpolation (default linear)");
    p.flag("drop-reversals", &drop_reversals, "skip samples moving backwards instead of failing");
    p.option("reference", &reference, "FILE", "time-domain stream whose frames are sampled");
    p.option("fill", &fill, "V", "value for positions outside the space stream (default: error)");
    p.option("threads", &threads, "N", "worker threads (default: the cores)");
    p.input(&input);
    p.output(&output);
  }
};

int channel(const rtw::Header& h, const std::string& name, const std::string& source) {
  try {
    return h.channel_index(name);
  } catch (rtw::DataError& e) {
    e.set_source(source);
    throw;
  }
}

void run_rate(const Options& o, const std::string& history) {
  namespace dsp = rtw::dsp;
  rtw::Input in(o.input);
  rtw::StreamReader reader(in);
  rtw::Header h = reader.header();
  const dsp::Ratio r = dsp::rational_factor(h.rate(), o.rate);
  dsp::ResampleOptions ro{o.beta, o.half_length};
  dsp::PolyphaseResampler rs(r.up, r.down, h.channels(), ro, o.threads);
  h.set_rate(o.rate);  // start stays: output sample 0 is at input sample 0
  h.add_history(history);
  rtw::Output out(o.output);
  rtw::StreamWriter writer(out, h);
  rtw::Frames block;
  auto emit = [&] {
    Eigen::MatrixXd y = rs.take();
    if (y.rows()) writer.write(rtw::Frames(y));
  };
  while (reader.read(block)) {
    rs.push(block);
    emit();
  }
  rs.finish();
  emit();
  out.commit();
}

void run_to_space(const Options& o, const std::string& history) {
  namespace dsp = rtw::dsp;
  rtw::Input in(o.input);
  rtw::StreamReader reader(in);
  rtw::Header h = reader.header();
  if (h.domain() != rtw::Domain::time)
    throw rtw::DataError(
        reader.source(),
        "--to-space needs a time-domain stream; this one is already in the space domain");
  const int pc = channel(h, o.position, reader.source());
  if (h.channels() < 2) throw rtw::DataError(reader.source(), "no channel besides the position");
  rtw::Frames all = reader.read_all();
  Eigen::VectorXd pos = all.col(pc);
  Eigen::MatrixXd values(all.rows(), h.channels() - 1);
  for (int c = 0, k = 0; c < h.channels(); ++c)
    if (c != pc) values.col(k++) = all.col(c);
  all.resize(0, 0);
  dsp::ToSpaceOptions so;
  so.spacing = o.spacing;
  so.interp = dsp::parse_interp(o.interp);
  so.drop_reversals = o.drop_reversals;
  dsp::SpaceSignal s;
  try {
    s = dsp::to_space(pos, values, so);
  } catch (rtw::DataError& e) {
    e.set_source(reader.source());
    throw;
  }
  h.remove_channel(pc);
  h.set_domain(rtw::Domain::space);
  h.set_rate(1.0 / o.spacing);
  h.set_start(s.start);
  h.add_history(history);
  rtw::Output out(o.output);
  rtw::StreamWriter writer(out, h);
  writer.write(rtw::Frames(s.values));
  out.commit();
}

void run_to_time(const Options& o, const std::string& history) {
  namespace dsp = rtw::dsp;
  if (o.reference.empty()) throw rtw::UsageError("--to-time needs --reference FILE");
  if (o.reference == "-" && (o.input == "-" || o.input.empty()))
    throw rtw::UsageError("only one of the input and --reference can be standard input");
  std::optional<double> fill;
  if (!o.fill.empty()) fill = rtw::cli::to_double("--fill", o.fill);
  const auto interp = dsp::parse_interp(o.interp);
  rtw::Input in(o.input);
  rtw::StreamReader reader(in);
  rtw::Header h = reader.header();
  if (h.domain() != rtw::Domain::space)
    throw rtw::DataError(reader.source(), "--to-time needs a space-domain stream");
  rtw::Input rin(o.reference);
  rtw::StreamReader rreader(rin);
  const rtw::Header& rh = rreader.header();
  if (rh.domain() != rtw::Domain::time)
    throw rtw::DataError(rreader.source(), "the --reference stream must be in the time domain");
  const int pc = channel(rh, o.position, rreader.source());
  rtw::Frames space = reader.read_all();
  Eigen::VectorXd pos = rreader.read_all().col(pc);
  Eigen::MatrixXd y;
  try {
    y = dsp::to_time(h.start(), h.rate(), Eigen::MatrixXd(space), pos, interp, fill);
  } catch (rtw::DataError& e) {
    e.set_source(reader.source());
    throw;
  }
  h.set_domain(rtw::Domain::time);
  h.set_rate(rh.rate());
  h.set_start(rh.start());
  h.add_history(history);
  rtw::Output out(o.output);
  rtw::StreamWriter writer(out, h);
  writer.write(rtw::Frames(y));
  out.commit();
}

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-resample", kUsage, argc, argv);
  Options o;
  o.register_on(tool.parser());
  return tool.run([&] {
    const int modes = (o.rate != 0) + o.to_space + o.to_time;
    if (modes != 1) throw rtw::UsageError("give exactly one of --rate, --to-space, --to-time");
    if (o.threads < 0) throw rtw::UsageError("--threads must be >= 0");
    if (o.rate != 0) {
      if (!(o.rate > 0)) throw rtw::UsageError("--rate must be positive");
      if (o.half_length < -1) throw rtw::UsageError("--half-length must be >= 0");
      if (!(o.beta >= 0)) throw rtw::UsageError("--window-beta must be >= 0");
      run_rate(o, tool.command_line());
      return;
    }
    if (o.position.empty()) throw rtw::UsageError("--to-space and --to-time need --position NAME");
    rtw::dsp::parse_interp(o.interp);
    if (o.to_space) {
      if (!(o.spacing > 0)) throw rtw::UsageError("--spacing must be positive");
      run_to_space(o, tool.command_line());
    } else {
      run_to_time(o, tool.command_line());
    }
  });
}
