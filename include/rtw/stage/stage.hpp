// The one shape of every streaming program: a Stage turns an input stream into an output stream
// (SoX's effects: start, flow, drain; netpbm's `outpam = inpam`: the output header is a copy of
// the input's, changed only where the operation changes it), and one driver, run(), does the
// reading, the writing, the history line and the error attribution for all of them.
//
// Adapters for the two common kinds of stage:
// - ChannelStage runs a per-channel Kernel on the chosen channels and passes every other channel
//   through, aligned frame by frame, and names what it derives by the one output-channel policy
//   (OutputChannels: append by default, --name, --replace);
// - WholeSignalStage serves an operation that needs the whole signal at once.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rtw/stream/stream.hpp"

#include "rtw/cli/cli.hpp"

namespace rtw::stage {

class Stage {
 public:
  virtual ~Stage() = default;
  // The output header for input header `in`. Called once, before push. Throws DataError
  // (without a source: the driver names the input) or UsageError.
  virtual Header header(const Header& in) = 0;
  // Input frames in; the output frames that are ready (maybe none).
  virtual Frames push(const Frames& in) = 0;
  // The end of the input: the remaining output frames.
  virtual Frames finish() = 0;
  // After each push and after finish the driver calls drain until it returns no frames: a stage
  // whose output is longer than a block hands it over block by block (a fine space grid; a
  // decreasing journey mapped onto an increasing grid comes out only after finish).
  virtual Frames drain() { return Frames(); }
  // A stage whose output header depends on the data (the start of a trimmed span) returns the
  // final header here; the driver writes the header together with the first output frames.
  virtual std::optional<Header> late_header() const { return std::nullopt; }
  // A stage that marks missing values NaN (rtw-align outside its segments) has them written.
  virtual bool writes_nonfinite() const { return false; }
  // An estimator's derived channels: each output column and the input column it is estimated
  // from (trust::with_trust appends their companions). Known after header().
  struct Derived {
    int input = 0, output = 0;
    int sd = -1;  // the estimator's own SD column of the output (a posterior SD), if it has one
  };
  virtual std::vector<Derived> derived() const { return {}; }
};

// Where the driver reads and writes, and what it records.
struct Pipe {
  std::string input = "-", output = "-";  // "-": standard input / output
  std::string history;                    // the command line, added as a `history` line
  StreamReader::Options read;             // e.g. allow_nonfinite
};

// reader -> stage.header -> history -> output -> push loop -> finish -> drain -> commit. Every
// DataError without a source is attributed to the input; the output is committed only on success.
void run(Stage& stage, const Pipe& pipe);

// The whole main of a streaming program whose stage is made from its options alone:
//   return rtw::stage::program<dsp::FilterOptions>("rtw-filter", kUsage, argc, argv,
//                                                    dsp::filter_stage);
// (options registered, -i/-o, the history line, errors to exit codes).
template <class Options, class MakeStage>
int program(const char* name, const char* usage, int argc, char** argv, MakeStage make_stage) {
  cli::Tool tool(name, usage, argc, argv);
  Options options;
  Pipe pipe;
  options.register_on(tool.parser());
  tool.parser().input(&pipe.input);
  tool.parser().output(&pipe.output);
  return tool.run([&] {
    pipe.history = tool.command_line();
    run(*make_stage(options), pipe);
  });
}

// The one output-channel policy of every program that derives a channel from an input channel:
// by default the result is appended under a documented name and every input channel is kept;
// --name NAME names it (one derived channel only); --replace puts it in place of its input.
struct OutputChannels {
  std::string name;
  bool replace = false;
  // Registers --name and --replace; `what` says what is derived (for the help text).
  void register_on(cli::Parser& p, const std::string& what);
  void validate() const;  // UsageError for --name together with --replace
};

// A derived channel: its name and unit.
struct Channel {
  std::string name, unit;
};

// Applies the policy to header `h`: derived[k] comes from input column `from[k]` (--name names
// derived[0] and needs one input column; --replace puts derived[k] in place of from[k]); the
// `extra` channels (further outputs, such as a model's states) are appended in any case.
// Returns the output column of each derived channel, then of each extra one. Throws UsageError
// for --name with several input columns and DataError (no source) when a name exists already.
std::vector<int> place_channels(Header& h, const std::vector<int>& from,
                                std::vector<Channel> derived, const OutputChannels& policy,
                                const std::vector<Channel>& extra = {});

// The GNSS position as recorded, kept by rtw-align(1) beside the corrected `position`, and the
// header key and value it writes to say so: a program that maps onto the track then takes the
// position as it is, and no longer subtracts align_shift.
inline constexpr const char* kRecordedPosition = "position_recorded";
inline constexpr const char* kPositionKey = "align_position";
inline constexpr const char* kPositionCorrected = "corrected";
// A position channel: "position" or kRecordedPosition. A position is never filtered,
// integrated or inverted, and never taken for a profile.
bool is_position(const std::string& name);

// The columns of the named channels (by name, or by index as a fallback), in stream order;
// with no names, every channel except the positions (is_position) and the trust companions
// NAME_valid and NAME_sd (companions.hpp). Throws DataError (no source) for an unknown channel or
// when nothing is left.
std::vector<int> select_channels(const Header& h, const std::vector<std::string>& names);

// A per-channel operation on the columns of a matrix (frames x channels). Its output may lag its
// input (a block filter), but over the whole stream it returns as many frames as it was given.
class Kernel {
 public:
  virtual ~Kernel() = default;
  virtual Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) = 0;
  virtual Eigen::MatrixXd finish() = 0;
};

// Runs a kernel over a whole signal, pushed in blocks of `block` frames (the last one shorter):
// the concatenated output.
Eigen::MatrixXd run_kernel(Kernel& k, const Eigen::Ref<const Eigen::MatrixXd>& x,
                           Eigen::Index block = kBlockFrames);

// A Kernel from a function of the whole signal: it collects its input and computes at the end.
class WholeKernel : public Kernel {
 public:
  using Function = std::function<Eigen::MatrixXd(const Eigen::MatrixXd&)>;
  explicit WholeKernel(Function f) : f_(std::move(f)) {}
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override;
  Eigen::MatrixXd finish() override;

 private:
  Function f_;
  std::vector<Eigen::MatrixXd> parts_;
};

// Frames in, any number out, in order: the input frames whose computed channels are not ready.
class FrameQueue {
 public:
  void push(Frames f);
  Frames pop(Eigen::Index n, Eigen::Index channels);
  Eigen::Index size() const { return size_; }

 private:
  std::deque<Frames> q_;
  Eigen::Index offset_ = 0, size_ = 0;
};

// Runs a Kernel on the selected channels; the other channels pass through aligned.
class ChannelStage : public Stage {
 public:
  struct Spec {
    std::vector<std::string> channels;  // --channel; empty: select_channels' default
    // Chooses the columns instead of select_channels(in, channels), when given.
    std::function<std::vector<int>(const Header& in)> select;
    // Output channel policy; with in_place the results always replace their inputs (a filter).
    OutputChannels output;
    bool in_place = false;
    // The derived channel of an input channel (name, unit) of stream `in`; identity when empty.
    std::function<Channel(const Header& in, const Channel&)> derive;
    // Further output columns of the kernel, after one per selected channel; always appended.
    std::vector<Channel> extra;
    // The kernel for the stream `in` and the selected columns (it may check their units).
    std::function<std::unique_ptr<Kernel>(const Header& in, const std::vector<int>& cols)> kernel;
  };
  explicit ChannelStage(Spec spec) : spec_(std::move(spec)) {}
  Header header(const Header& in) override;
  Frames push(const Frames& in) override;
  Frames finish() override;
  std::vector<Derived> derived() const override;

 private:
  Frames merge(const Eigen::MatrixXd& y);
  Spec spec_;
  std::unique_ptr<Kernel> kernel_;
  std::vector<int> from_, to_;
  int in_channels_ = 0, out_channels_ = 0;
  bool keep_input_ = false;  // some input channel survives: queue the input frames
  FrameQueue pending_;
};

// A stage that needs the whole signal: it collects every frame and computes at the end. The
// header function gives the output header as far as it is known before the data (it validates
// the options against the input); process returns the whole result.
class WholeSignalStage : public Stage {
 public:
  using HeaderFunction = std::function<Header(const Header& in)>;
  using Process = std::function<Signal(Signal in)>;
  WholeSignalStage(HeaderFunction header, Process process)
      : header_fn_(std::move(header)), process_(std::move(process)) {}
  Header header(const Header& in) override;
  Frames push(const Frames& in) override;
  Frames finish() override;
  std::optional<Header> late_header() const override { return result_header_; }

 private:
  HeaderFunction header_fn_;
  Process process_;
  Header in_;
  std::vector<Frames> parts_;
  std::optional<Header> result_header_;
};

}  // namespace rtw::stage
