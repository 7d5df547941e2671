// The stage driver, the output-channel policy and the two stage adapters (rtw/stage/stage.hpp).
#include "rtw/stage/stage.hpp"

#include <algorithm>
#include <set>

#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/stage/companions.hpp"

namespace rtw::stage {

void run(Stage& stage, const Pipe& pipe) {
  Input in(pipe.input);
  StreamReader reader(in, pipe.read);
  with_source(reader.source(), [&] {
    Header h = stage.header(reader.header());
    Output out(pipe.output);
    std::optional<StreamWriter> writer;
    auto emit = [&](const Frames& f) {
      if (!writer) {
        Header final = stage.late_header().value_or(h);
        final.add_history(pipe.history);
        writer.emplace(
            out, final,
            StreamWriter::Options{pipe.read.allow_nonfinite || stage.writes_nonfinite()});
      }
      if (f.rows()) writer->write(f);
    };
    Frames block;
    auto drain = [&] {
      for (Frames f = stage.drain(); f.rows(); f = stage.drain()) emit(f);
    };
    while (reader.read(block)) {
      Frames f = stage.push(block);
      if (f.rows()) emit(f);
      drain();
    }
    emit(stage.finish());
    drain();
    out.commit();
  });
}

void OutputChannels::register_on(cli::Parser& p, const std::string& what) {
  p.option("name", &name, "NAME", "name of the " + what + " channel");
  p.flag("replace", &replace, "the " + what + " channel replaces its input channel");
}

void OutputChannels::validate() const {
  if (replace && !name.empty()) throw UsageError("give --name or --replace, not both");
}

std::vector<int> place_channels(Header& h, const std::vector<int>& from,
                                std::vector<Channel> derived, const OutputChannels& policy,
                                const std::vector<Channel>& extra) {
  policy.validate();
  if (!policy.name.empty()) {
    if (from.size() != 1)
      throw UsageError("--name names one derived channel, but " + std::to_string(from.size()) +
                       " channels are processed (choose one with --channel)");
    derived[0].name = policy.name;
  }
  derived.insert(derived.end(), extra.begin(), extra.end());
  auto names = h.names();
  auto units = h.units();
  // The names that stay (a replaced input channel's name is free), looked up in a set: with
  // thousands of channels a scan per derived channel would be quadratic.
  std::vector<bool> replaced(names.size(), false);
  if (policy.replace)
    for (int c : from) replaced[static_cast<std::size_t>(c)] = true;
  std::set<std::string, std::less<>> kept;
  for (std::size_t c = 0; c < names.size(); ++c)
    if (!replaced[c]) kept.insert(names[c]);
  for (const auto& d : derived)
    if (kept.count(d.name))
      throw DataError("the stream has a channel '" + d.name +
                      "' already (choose another with --name, or --replace)");
  std::vector<int> to;
  for (std::size_t k = 0; k < derived.size(); ++k) {
    if (policy.replace && k < from.size()) {
      names[from[k]] = derived[k].name;
      units[from[k]] = derived[k].unit;
      to.push_back(from[k]);
    } else {
      names.push_back(derived[k].name);
      units.push_back(derived[k].unit);
      to.push_back(static_cast<int>(names.size()) - 1);
    }
  }
  h.set_channels(names, units);
  return to;
}

bool is_position(const std::string& name) {
  return name == "position" || name == kRecordedPosition;
}

std::vector<int> select_channels(const Header& h, const std::vector<std::string>& names) {
  std::vector<int> idx;
  if (names.empty()) {
    const auto all = h.names();
    for (int c = 0; c < h.channels(); ++c)
      if (!is_position(all[c]) && !is_companion(all[c])) idx.push_back(c);
  } else {
    for (const auto& n : names) {
      const int c = h.channel_index(n);
      if (std::find(idx.begin(), idx.end(), c) == idx.end()) idx.push_back(c);
    }
  }
  if (idx.empty()) throw DataError("no channel to process (name one with --channel)");
  std::sort(idx.begin(), idx.end());
  return idx;
}

Eigen::MatrixXd run_kernel(Kernel& k, const Eigen::Ref<const Eigen::MatrixXd>& x,
                           Eigen::Index block) {
  std::vector<Eigen::MatrixXd> parts;
  for (Eigen::Index i = 0; i < x.rows(); i += block)
    parts.push_back(k.push(x.middleRows(i, std::min(block, x.rows() - i))));
  parts.push_back(k.finish());
  Eigen::Index n = 0;
  for (const auto& p : parts) n += p.rows();
  Eigen::MatrixXd y(n, parts.back().cols());
  for (Eigen::Index at = 0; const auto& p : parts) {
    y.middleRows(at, p.rows()) = p;
    at += p.rows();
  }
  return y;
}

Eigen::MatrixXd WholeKernel::push(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  if (x.rows()) parts_.emplace_back(x);
  return Eigen::MatrixXd(0, x.cols());
}

Eigen::MatrixXd WholeKernel::finish() {
  Eigen::Index n = 0;
  for (const auto& p : parts_) n += p.rows();
  Eigen::MatrixXd all(n, parts_.empty() ? 0 : parts_[0].cols());
  for (Eigen::Index at = 0; auto& p : parts_) {
    all.middleRows(at, p.rows()) = p;
    at += p.rows();
    p.resize(0, 0);
  }
  parts_.clear();
  return f_(all);
}

void FrameQueue::push(Frames f) {
  if (f.rows() == 0) return;
  size_ += f.rows();
  q_.push_back(std::move(f));
}

Frames FrameQueue::pop(Eigen::Index n, Eigen::Index channels) {
  Frames out(n, channels);
  Eigen::Index done = 0;
  while (done < n) {
    Frames& front = q_.front();
    const Eigen::Index take = std::min(n - done, front.rows() - offset_);
    out.middleRows(done, take) = front.middleRows(offset_, take);
    done += take;
    offset_ += take;
    if (offset_ == front.rows()) q_.pop_front(), offset_ = 0;
  }
  size_ -= n;
  return out;
}

Header ChannelStage::header(const Header& in) {
  from_ = spec_.select ? spec_.select(in) : select_channels(in, spec_.channels);
  std::vector<Channel> derived;
  const auto names = in.names(), units = in.units();
  for (int c : from_) {
    const Channel ch{names[c], units[c]};
    derived.push_back(spec_.derive ? spec_.derive(in, ch) : ch);
  }
  Header out = in;
  OutputChannels policy = spec_.output;
  if (spec_.in_place) policy = {.name = "", .replace = true};
  to_ = place_channels(out, from_, std::move(derived), policy, spec_.extra);
  in_channels_ = in.channels();
  out_channels_ = out.channels();
  keep_input_ = !(policy.replace && static_cast<int>(from_.size()) == in_channels_);
  kernel_ = spec_.kernel(in, from_);
  return out;
}

Frames ChannelStage::merge(const Eigen::MatrixXd& y) {
  if (y.rows() == 0) return Frames(0, out_channels_);
  Frames f(y.rows(), out_channels_);
  if (keep_input_) f.leftCols(in_channels_) = pending_.pop(y.rows(), in_channels_);
  for (std::size_t k = 0; k < to_.size(); ++k) f.col(to_[k]) = y.col(static_cast<Eigen::Index>(k));
  return f;
}

Frames ChannelStage::push(const Frames& in) {
  Eigen::MatrixXd x(in.rows(), static_cast<Eigen::Index>(from_.size()));
  for (std::size_t k = 0; k < from_.size(); ++k)
    x.col(static_cast<Eigen::Index>(k)) = in.col(from_[k]);
  if (keep_input_) pending_.push(in);
  return merge(kernel_->push(x));
}

Frames ChannelStage::finish() {
  Frames f = merge(kernel_->finish());
  if (pending_.size())
    throw DataError("internal: a kernel returned fewer frames than it was given");
  return f;
}

std::vector<Stage::Derived> ChannelStage::derived() const {
  std::vector<Derived> d;
  for (std::size_t k = 0; k < from_.size(); ++k) d.push_back({from_[k], to_[k]});
  return d;
}

Header WholeSignalStage::header(const Header& in) {
  in_ = in;
  return header_fn_(in);
}

Frames WholeSignalStage::push(const Frames& in) {
  if (in.rows()) parts_.push_back(in);
  return Frames(0, 0);
}

Frames WholeSignalStage::finish() {
  Signal s{in_, Frames()};
  Eigen::Index n = 0;
  for (const auto& p : parts_) n += p.rows();
  s.frames.resize(n, in_.channels());
  for (Eigen::Index at = 0; auto& p : parts_) {
    s.frames.middleRows(at, p.rows()) = p;
    at += p.rows();
    p.resize(0, 0);
  }
  parts_.clear();
  Signal out = process_(std::move(s));
  result_header_ = std::move(out.header);
  return std::move(out.frames);
}

}  // namespace rtw::stage
