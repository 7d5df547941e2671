// rtw-filter: Butterworth filtering, zero-phase (scipy.signal.sosfiltfilt) or causal (sosfilt).
#include <limits>

#include <algorithm>

#include "rtw/cli.hpp"
#include "rtw/dsp/channels.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/error.hpp"
#include "rtw/stream.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-filter (--bandpass LO HI | --lowpass F | --highpass F | --bandstop LO HI)\n"
    "                  [--order N] [--causal] [--pad odd|even|constant|none] [--padlen N]\n"
    "                  [--channel NAME ...] [-i IN] [-o OUT]\n"
    "Digital Butterworth filter (bilinear transform with prewarping, second-order sections).\n"
    "Frequencies in Hz (time domain) or cycles per metre (space domain). Default zero-phase,\n"
    "equal to scipy.signal.sosfiltfilt(butter(N, Wn, btype, fs=rate, output='sos'), x);\n"
    "--causal equals sosfilt with zero initial state. Without --channel every channel except\n"
    "one named 'position' is filtered; the others pass through untouched.\n";

struct Options {
  std::string input = "-", output = "-", pad = "odd";
  std::string btype;
  std::vector<double> cutoffs;
  int order = 2, padlen = -1, threads = 0;
  bool causal = false;
  std::vector<std::string> channels;

  void band(const std::string& type, std::span<const std::string> v) {
    if (!btype.empty())
      throw rtw::UsageError("give one of --bandpass, --lowpass, --highpass, --bandstop");
    btype = type;
    for (const auto& s : v) cutoffs.push_back(rtw::cli::to_double("--" + type, s));
  }
  void register_on(rtw::cli::Parser& p) {
    p.option("bandpass", 2, "LO HI", "band-pass from LO to HI",
             [this](auto v) { band("bandpass", v); });
    p.option("bandstop", 2, "LO HI", "band-stop from LO to HI",
             [this](auto v) { band("bandstop", v); });
    p.option("lowpass", 1, "F", "low-pass at F", [this](auto v) { band("lowpass", v); });
    p.option("highpass", 1, "F", "high-pass at F", [this](auto v) { band("highpass", v); });
    p.option("order", &order, "N", "order as scipy.signal.butter's N, 1..20 (default 2)");
    p.flag("causal", &causal, "filter forwards only (sosfilt, zero initial state)");
    p.option("pad", &pad, "TYPE", "zero-phase edge extension: odd (default), even, constant, none");
    p.option("padlen", &padlen, "N", "samples of extension at each end (default SciPy's)");
    p.option("channel", &channels, "NAME", "filter this channel (repeatable)");
    p.option("threads", &threads, "N", "worker threads (default: the cores)");
    p.input(&input);
    p.output(&output);
  }
};

}  // namespace

int main(int argc, char** argv) {
  rtw::dsp::keep_freed_memory();
  rtw::cli::Tool tool("rtw-filter", kUsage, argc, argv);
  Options o;
  o.register_on(tool.parser());
  return tool.run([&] {
    namespace dsp = rtw::dsp;
    if (o.btype.empty())
      throw rtw::UsageError("give one of --bandpass, --lowpass, --highpass, --bandstop");
    if (o.order < 1 || o.order > 20)
      throw rtw::UsageError("--order must be 1..20, not " + std::to_string(o.order));
    dsp::PadOptions pad{dsp::parse_pad_type(o.pad), o.padlen};
    if (o.padlen < -1) throw rtw::UsageError("--padlen must be >= 0");
    if (o.causal && (o.padlen >= 0 || o.pad != "odd"))
      throw rtw::UsageError("--pad and --padlen apply to zero-phase filtering, not --causal");
    if (o.threads < 0) throw rtw::UsageError("--threads must be >= 0");
    rtw::Input in(o.input);
    rtw::StreamReader reader(in);
    rtw::Header h = reader.header();
    // The cut-offs are checked against this stream's Nyquist frequency: a usage error.
    const dsp::Sos sos =
        dsp::design_butterworth(o.order, dsp::parse_band_type(o.btype), o.cutoffs, h.rate());
    const auto cols = dsp::select_channels(h, o.channels, reader.source());
    h.add_history(tool.command_line());
    rtw::Output out(o.output);
    rtw::StreamWriter writer(out, h);
    rtw::Frames block;
    const int nch = static_cast<int>(cols.size());
    if (o.causal) {
      dsp::CausalFilter f(sos, nch);
      while (reader.read(block)) {
        Eigen::MatrixXd x = dsp::gather(block, cols);
        f.process(x);
        dsp::scatter(x, cols, block);
        writer.write(block);
      }
    } else {
      dsp::ZeroPhaseFilter::Options zo;
      zo.pad = pad;
      zo.threads = o.threads;
      dsp::ZeroPhaseFilter f(sos, nch, zo);
      dsp::FrameQueue pending;  // frames whose filtered channels are not ready yet
      // Frames wait in `pending` only when some channel passes through untouched.
      const bool passthrough = static_cast<int>(cols.size()) < h.channels();
      auto emit = [&] {
        const Eigen::Index ready = f.ready();
        for (Eigen::Index i = 0; i < ready; i += rtw::kBlockFrames) {
          const Eigen::Index n = std::min(rtw::kBlockFrames, ready - i);
          rtw::Frames frames =
              passthrough ? pending.pop(n, h.channels()) : rtw::Frames(n, h.channels());
          for (int k = 0; k < nch; ++k)
            frames.col(cols[k]) = Eigen::Map<const Eigen::VectorXd>(f.output(k) + i, n);
          writer.write(frames);
        }
        f.drop_output();
      };
      try {
        while (reader.read(block)) {
          f.push(dsp::gather(block, cols));
          if (passthrough) pending.push(block);
          emit();
        }
        f.finish();
      } catch (rtw::DataError& e) {
        if (!e.source().empty()) throw;
        std::string what = e.what();
        if (what.find("pad length") != std::string::npos)
          what += " (for a shorter signal, shorten it with --padlen N or --pad none)";
        throw rtw::DataError(reader.source(), what);
      }
      emit();
    }
    out.commit();
  });
}
