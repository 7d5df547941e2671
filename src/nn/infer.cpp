// Running a trained model over a stream block by block, and rtw-cnn's stage and options
// (rtw/nn/infer.hpp).
#include "rtw/nn/infer.hpp"

#include <algorithm>
#include <cmath>

#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/parallel.hpp"

namespace rtw::nn {

Extent response_extent(const Network<float>& net) {
  const int stack = net.stack_half();
  if (!net.has_linear()) return {stack, stack};
  return {std::max(stack, net.linear().left()), std::max(stack, net.linear().right())};
}

Extent response_extent(const Model& model, Mode mode) {
  const Extent e = response_extent(model.encoder), d = response_extent(model.decoder);
  switch (mode) {
    case Mode::encode:
      return e;
    case Mode::decode:
      return d;
    case Mode::both:
      break;
  }
  // The decoder runs on the encoder's output; the physics ABA takes one sample each side.
  return {e.before + std::max(d.before, 1), e.after + std::max(d.after, 1)};
}

Eigen::VectorXd linear_response(const LinearPath<float>& path) {
  // y[i] = sum_j g[j] x[i + lead - j]: tap j weighs the input k = j - lead samples before.
  const Eigen::Index half = std::max(path.left(), path.right());
  Eigen::VectorXd h = Eigen::VectorXd::Zero(2 * half + 1);
  for (int j = 0; j < path.taps(); ++j) h(half + j - path.lead) = path.g(j);
  return h;
}

trust::Extent trust_extent(const Model& model, Mode mode, double rate, double band_low) {
  const Network<float>& net = mode == Mode::decode ? model.decoder : model.encoder;
  trust::Extent e{net.stack_half(), net.stack_half()};
  if (net.has_linear()) {
    const trust::Extent l = trust::band_extent(linear_response(net.linear()), rate, band_low);
    e.before = std::max(e.before, l.before);
    e.after = std::max(e.after, l.after);
  }
  return e;
}

Runner::Runner(const Model& model, const Header& in, RunOptions o)
    : model_(model), o_(std::move(o)), out_header_(in) {
  if (in.domain() != Domain::time)
    throw DataError("the stream is in the space domain; the model works in time");
  if (std::abs(in.rate() - model.rate) > 1e-6 * model.rate)
    throw DataError("rate " + format_number(in.rate()) +
                    " differs from the model's training rate " + format_number(model.rate) +
                    " (resample first)");
  const bool aba_in = o_.mode != Mode::decode;
  std::string channel = o_.channel;
  if (channel.empty()) channel = aba_in ? model.input_name : model.target_name;
  in_channel_ = in.channel_index(channel);
  in_columns_ = in.channels();
  const Extent e = response_extent(model, o_.mode);
  margin_ = std::max(e.before, e.after);
  if (o_.chunk <= 0) o_.chunk = std::max<Eigen::Index>(16384, 4 * margin_);

  // The one output-channel policy (stage::place_channels); --both adds four more channels.
  std::vector<stage::Channel> extra;
  if (o_.mode == Mode::both)
    extra = {{"aba_decoder", model.input_unit},
             {"aba_physics", model.input_unit},
             {"trust_decoder", model.input_unit},
             {"trust_physics", model.input_unit}};
  const stage::Channel derived = o_.mode == Mode::decode
                                     ? stage::Channel{"aba_decoder", model.input_unit}
                                     : stage::Channel{"profile", model.target_unit};
  out_columns_ = stage::place_channels(out_header_, {in_channel_}, {derived}, o_.output, extra);
  trust_n_ = std::max<Eigen::Index>(1, std::llround(o_.trust_window * model.rate));
  // The rings grow with the samples seen (compute): a window longer than the stream costs
  // the stream's length, not the option's.
  ring_dec_.clear();
  ring_ph_.clear();
  pending_.resize(0, in_columns_);
  if (o_.mode == Mode::both && model.physics == Physics::qcar) {
    vehicle_ = std::make_shared<const qcar::QuarterCarOperator>(model.vehicle, model.rate);
    vehicle_stream_.emplace(*vehicle_);
  }
}

double Runner::input_at(Eigen::Index t) const {
  if (t < 0) return before_[static_cast<std::size_t>(-t - 1)];
  const Eigen::Index total = buf_start_ + pending_.rows();
  if (t >= total) return after_[static_cast<std::size_t>(t - total)];
  return pending_(t - buf_start_, in_channel_);
}

Mat<double> Runner::compute(Eigen::Index begin, Eigen::Index end, Eigen::Index seg_begin,
                            Eigen::Index seg_end, bool seg_at_end) const {
  const Model& m = model_;
  const Eigen::Index L = seg_end - seg_begin;
  const bool aba_in = o_.mode != Mode::decode;
  const Normalisation& ns = aba_in ? m.input : m.target;
  Mat<float> x(L, 1);
  for (Eigen::Index t = 0; t < L; ++t)
    x(t, 0) = static_cast<float>((input_at(seg_begin + t) - ns.mean) / ns.std);
  const Eigen::Index off = begin - seg_begin, n = end - begin;
  Mat<double> out;
  // Only the rows needed are computed (forward_rows): a long linear path's context costs its FFT,
  // not the stack's work.
  if (o_.mode == Mode::decode) {
    Mat<float> a = m.decoder.forward_rows(x, off, n);
    out = (a.col(0).cast<double>().array() * m.input.std + m.input.mean).matrix();
    return out;
  }
  // The decoder and the physics model need u_hat max(rd, 1) samples beyond each side.
  const Eigen::Index rd = o_.mode == Mode::both ? std::max(m.decoder.receptive_half(), 1) : 0;
  const Eigen::Index ub = std::max<Eigen::Index>(0, off - rd), ue = std::min(L, off + n + rd);
  Mat<float> u = m.encoder.forward_rows(x, ub, ue - ub);
  const Eigen::Index uo = off - ub;  // row of output 0 in u
  out.resize(n, o_.mode == Mode::encode ? 1 : 3);
  out.col(0) =
      (u.col(0).segment(uo, n).cast<double>().array() * m.target.std + m.target.mean).matrix();
  if (o_.mode == Mode::encode) return out;
  // The decoder runs over u_hat odd-extended about the profile's end samples, as --decode
  // extends its input (the same values: the extension made in double from the float u_hat),
  // so that aba_decoder is --decode applied to the profile.
  const Eigen::Index rows = ue - ub, ext = std::min<Eigen::Index>(rd, rows - 1);
  const Eigen::Index pre = seg_begin + ub == 0 ? ext : 0;
  const Eigen::Index post = seg_at_end && ue == L ? ext : 0;
  Mat<float> ux(pre + rows + post, 1);
  ux.middleRows(pre, rows) = u;
  for (Eigen::Index k = 1; k <= pre; ++k)
    ux(pre - k, 0) = static_cast<float>(2.0 * u(0, 0) - static_cast<double>(u(k, 0)));
  for (Eigen::Index k = 1; k <= post; ++k)
    ux(pre + rows - 1 + k, 0) =
        static_cast<float>(2.0 * u(rows - 1, 0) - static_cast<double>(u(rows - 1 - k, 0)));
  Mat<float> a = m.decoder.forward_rows(ux, pre + uo, n);
  out.col(1) = (a.col(0).cast<double>().array() * m.input.std + m.input.mean).matrix();
  // A quarter-car model's physics ABA is a recursion over the whole stream (emit).
  if (vehicle_) {
    out.col(2).setZero();
    return out;
  }
  // a_ph = d^2 u / dt^2 by the central second difference (the physics model of equation (9)),
  // in the ABA's unit; at the first and last sample of the stream the neighbour's value.
  const double k = m.physics_scale() * m.rate * m.rate * m.target.std;
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Index t = off + i;
    if (t == 0) t = 1;
    if (seg_at_end && t == L - 1) t = L - 2;
    if (t < 1 || t + 1 >= L) {
      out(i, 2) = 0;  // fewer than three samples in the whole stream
      continue;
    }
    const Eigen::Index r = t - ub;
    out(i, 2) = k * (static_cast<double>(u(r + 1, 0)) - 2.0 * u(r, 0) + u(r - 1, 0));
  }
  return out;
}

Frames Runner::emit(Eigen::Index out_end, bool at_end) {
  const Eigen::Index total = buf_start_ + pending_.rows();
  if (pad_ < 0) {
    // The extension before the start, 2 x[0] - x[k], k = 1..pad_ (the frames are still all
    // held: nothing was emitted). A stream shorter than margin_ + 1 frames is whole here.
    pad_ = o_.mode != Mode::decode ? 0
           : at_end                ? std::min<Eigen::Index>(margin_, total - 1)
                                   : margin_;
    before_.resize(static_cast<std::size_t>(pad_));
    for (Eigen::Index k = 1; k <= pad_; ++k)
      before_[static_cast<std::size_t>(k - 1)] =
          2 * pending_(0, in_channel_) - pending_(k, in_channel_);
  }
  if (at_end) {
    // The extension after the end, 2 x[n-1] - x[n-1-k]: the last margin_ + 1 frames are held.
    after_.resize(static_cast<std::size_t>(pad_));
    const Eigen::Index last = pending_.rows() - 1;
    for (Eigen::Index k = 1; k <= pad_; ++k)
      after_[static_cast<std::size_t>(k - 1)] =
          2 * pending_(last, in_channel_) - pending_(last - k, in_channel_);
  }
  const Eigen::Index first = -pad_, stop = at_end ? total + pad_ : total;
  const Eigen::Index begin = emitted_, n = out_end - begin;
  // Split the chunk into one part per thread, each with its own overlap.
  const Eigen::Index parts = std::clamp<Eigen::Index>(n / 1024, 1, std::max(1, o_.threads));
  std::vector<Mat<double>> results(parts);
  parallel_for(parts, o_.threads, [&](std::size_t p) {
    const Eigen::Index pb = begin + n * static_cast<Eigen::Index>(p) / parts;
    const Eigen::Index pe = begin + n * static_cast<Eigen::Index>(p + 1) / parts;
    const Eigen::Index sb = std::max<Eigen::Index>(first, pb - margin_);
    const Eigen::Index se = std::min(stop, pe + margin_);
    results[p] = compute(pb, pe, sb, se, at_end && se == stop);
  });

  Frames out(n, out_header_.channels());
  const auto& to = out_columns_;
  const double metres = length_to_metres(model_.target_unit),
               si = acceleration_to_si(model_.input_unit);
  Eigen::Index row = 0;
  for (const auto& r : results)
    for (Eigen::Index i = 0; i < r.rows(); ++i, ++row) {
      const auto src = pending_.row(begin + row - buf_start_);
      out.row(row).head(in_columns_) = src;
      out(row, to[0]) = r(i, 0);
      if (o_.mode != Mode::both) continue;
      const double a = src(in_channel_);
      out(row, to[1]) = r(i, 1);
      out(row, to[2]) = vehicle_ ? vehicle_stream_->push(r(i, 0) * metres) / si : r(i, 2);
      // Trailing RMS over trust_n_ samples of decoder and physics reconstruction errors: the
      // paper's measure of trustworthiness without reference data.
      const double ed = (r(i, 1) - a) * (r(i, 1) - a), ep = (r(i, 2) - a) * (r(i, 2) - a);
      const std::size_t slot = static_cast<std::size_t>(trust_count_ % trust_n_);
      if (slot == ring_dec_.size()) ring_dec_.push_back(0.0), ring_ph_.push_back(0.0);
      sum_dec_ += ed - ring_dec_[slot];
      sum_ph_ += ep - ring_ph_[slot];
      ring_dec_[slot] = ed;
      ring_ph_[slot] = ep;
      ++trust_count_;
      const double w = static_cast<double>(std::min(trust_count_, trust_n_));
      out(row, to[3]) = std::sqrt(std::max(0.0, sum_dec_) / w);
      out(row, to[4]) = std::sqrt(std::max(0.0, sum_ph_) / w);
    }
  emitted_ = out_end;
  // Keep the context the next chunk needs.
  const Eigen::Index keep_from = std::max(buf_start_, emitted_ - margin_);
  const Eigen::Index drop = keep_from - buf_start_;
  if (drop > 0) {
    Frames rest = pending_.bottomRows(pending_.rows() - drop);
    pending_.swap(rest);
    buf_start_ = keep_from;
  }
  return out;
}

Frames Runner::push(const Frames& block) {
  const Eigen::Index old = pending_.rows();
  pending_.conservativeResize(old + block.rows(), in_columns_);
  pending_.bottomRows(block.rows()) = block;
  const Eigen::Index step = o_.chunk * std::max(1, o_.threads);
  Frames out(0, out_header_.channels());
  while (buf_start_ + pending_.rows() - emitted_ >= step + margin_) {
    Frames part = emit(emitted_ + step, false);
    Frames joined(out.rows() + part.rows(), out.cols());
    joined << out, part;
    out.swap(joined);
  }
  return out;
}

Frames Runner::finish() {
  const Eigen::Index total = buf_start_ + pending_.rows();
  if (total == emitted_) return Frames(0, out_header_.channels());
  return emit(total, true);
}

Header CnnStage::header(const Header& in) {
  runner_.emplace(model_, in, options_);
  return runner_->header();
}

void CnnOptions::register_on(cli::Parser& p) {
  p.option("model", &model, "FILE", "the .rtwm model (rtw-train)");
  p.flag("encode", &encode, "ABA in, channel 'profile' out");
  p.flag("decode", &decode, "profile in, channel 'aba_decoder' out");
  p.flag("both", &both,
         "ABA in: profile, aba_decoder, aba_physics, trust_decoder, trust_physics out");
  p.option("channel", &run.channel, "NAME", "input channel",
           cli::Default::words("the channel the model was trained on"));
  run.output.register_on(p, "output (--encode, --decode)");
  trust.register_on(p);
  p.option("trust-window", &run.trust_window, "S",
           "seconds of the trailing RMS of the trust channels");
  p.threads(&run.threads);
}

RunOptions CnnOptions::validated() const {
  if (model.empty()) throw UsageError("give --model FILE");
  if (encode + decode + both != 1) throw UsageError("give one of --encode, --decode or --both");
  if (both && (run.output.replace || !run.output.name.empty()))
    throw UsageError("--replace and --name go with --encode or --decode");
  run.output.validate();
  if (!(run.trust_window > 0) || run.trust_window > 86400)
    throw UsageError("--trust-window must lie in (0, 86400] s, not " +
                     format_number(run.trust_window));
  RunOptions r = run;
  r.mode = encode ? Mode::encode : decode ? Mode::decode : Mode::both;
  r.threads = cli::resolve_threads(run.threads);
  trust.validate();
  return r;
}

std::unique_ptr<stage::Stage> cnn_stage(const Model& model, const RunOptions& run,
                                        const trust::TrustOptions& trust) {
  const double band_low = trust.validity.band_low;
  const Mode mode = run.mode;
  trust::Method method{.extent = [&model, mode, band_low](const Header& in) {
    return trust_extent(model, mode, in.rate(), band_low);
  }};
  return trust::with_trust(std::make_unique<CnnStage>(model, run), std::move(method), trust);
}

}  // namespace rtw::nn
