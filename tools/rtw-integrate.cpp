// rtw-integrate: acceleration to velocity or displacement (trapezoidal rule) with a zero-phase
// Butterworth high-pass after each integration against drift.
#include <algorithm>

#include "rtw/cli.hpp"
#include "rtw/dsp/channels.hpp"
#include "rtw/dsp/integrate.hpp"
#include "rtw/error.hpp"
#include "rtw/stream.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-integrate [--times 1|2] [--highpass F] [--order N] [--channel NAME ...]\n"
    "                     [-i IN] [-o OUT]\n"
    "Integrates in the stream's own domain (scipy.integrate.cumulative_trapezoid, initial 0) and\n"
    "after each integration removes drift with a zero-phase Butterworth high-pass (sosfiltfilt)\n"
    "at F: default 1 Hz in the time domain, 0.3 cycles/m in the space domain; 0 turns it off.\n"
    "Units follow: m/s^2 -> m/s -> m. Without --channel every channel except 'position'.\n";

struct Options {
  std::string input = "-", output = "-";
  int times = 1, order = 2, threads = 0;
  double highpass = -1;
  std::vector<std::string> channels;
  void register_on(rtw::cli::Parser& p) {
    p.option("times", &times, "1|2", "integrate once (velocity, default) or twice (displacement)");
    p.option("highpass", &highpass, "F", "drift high-pass cut-off (0: none)");
    p.option("order", &order, "N", "order of the drift high-pass (default 2)");
    p.option("channel", &channels, "NAME", "integrate this channel (repeatable)");
    p.option("threads", &threads, "N", "worker threads (default: the cores)");
    p.input(&input);
    p.output(&output);
  }
};

}  // namespace

int main(int argc, char** argv) {
  rtw::dsp::keep_freed_memory();
  rtw::cli::Tool tool("rtw-integrate", kUsage, argc, argv);
  Options o;
  o.register_on(tool.parser());
  return tool.run([&] {
    namespace dsp = rtw::dsp;
    if (o.times < 1 || o.times > 2) throw rtw::UsageError("--times must be 1 or 2");
    if (o.highpass < 0 && o.highpass != -1) throw rtw::UsageError("--highpass must be >= 0");
    if (o.order < 1 || o.order > 20) throw rtw::UsageError("--order must be 1..20");
    if (o.threads < 0) throw rtw::UsageError("--threads must be >= 0");
    rtw::Input in(o.input);
    rtw::StreamReader reader(in);
    rtw::Header h = reader.header();
    dsp::IntegrateOptions io;
    io.times = o.times;
    io.cutoff = o.highpass;
    io.order = o.order;
    dsp::Integrator integ(h.rate(), h.domain(), 0, io);  // validates the cut-off (usage error)
    const auto cols = dsp::select_channels(h, o.channels, reader.source());
    dsp::Integrator f(h.rate(), h.domain(), static_cast<int>(cols.size()), io, o.threads);
    auto names = h.names();
    auto units = h.units();
    for (int c : cols)
      for (int t = 0; t < o.times; ++t) units[c] = dsp::integrated_unit(units[c], h.axis_unit());
    h.set_channels(names, units);
    h.add_history(tool.command_line());
    rtw::Output out(o.output);
    rtw::StreamWriter writer(out, h);
    rtw::Frames block;
    dsp::FrameQueue pending;
    auto emit = [&] {
      const Eigen::MatrixXd y = f.take();
      for (Eigen::Index i = 0; i < y.rows(); i += rtw::kBlockFrames) {
        const Eigen::Index n = std::min(rtw::kBlockFrames, y.rows() - i);
        rtw::Frames frames = pending.pop(n, h.channels());
        dsp::scatter(y.middleRows(i, n), cols, frames);
        writer.write(frames);
      }
    };
    try {
      while (reader.read(block)) {
        f.push(dsp::gather(block, cols));
        pending.push(block);
        emit();
      }
      f.finish();
    } catch (rtw::DataError& e) {
      if (!e.source().empty()) throw;
      std::string what = e.what();
      if (what.find("pad length") != std::string::npos)
        what += " of the drift high-pass (--highpass 0 turns it off)";
      throw rtw::DataError(reader.source(), what);
    }
    emit();
    out.commit();
  });
}
