// Training with the loss of eq. 9 (rtw/nn/train.hpp); its options are train_options.cpp.
#include "rtw/nn/train.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/nn/parallel.hpp"
#include "rtw/parallel.hpp"
#include "rtw/stream/stream.hpp"
#include "rtw/wiener/wiener.hpp"

namespace rtw::nn {

namespace {
// a_ph (ABA units) = scale * rate^2 * D2(u_raw), u_raw = sd_u * u_n + mu_u; then normalised.
double second_difference_gain(const Model& m) {
  return m.physics_scale() * m.rate * m.rate * m.target.std / m.input.std;
}
}  // namespace

LossConfig loss_config(const Model& m) {
  LossConfig c;
  c.decoder_weight = m.lambda * m.beta;
  c.physics_weight = m.physics != Physics::none ? m.lambda * (1 - m.beta) : 0.0;
  c.k = second_difference_gain(m);
  c.offset = -m.input.mean / m.input.std;
  if (m.physics == Physics::qcar) {
    // a_ph (ABA units) = scale * H(u_raw) = scale * sd_u * H(u_n): H of a constant is 0 (the
    // rest state on u[0] is the static equilibrium).
    c.vehicle = std::make_shared<const qcar::QuarterCarOperator>(m.vehicle, m.rate);
    c.k = m.physics_scale() * m.target.std / m.input.std;
    c.warmup = c.vehicle->settling(0.01);
  }
  return c;
}

Eigen::Index context_before(const Model& m, const LossConfig& cfg) {
  return m.encoder.receptive_half() +
         std::max({Eigen::Index{m.decoder.receptive_half()}, Eigen::Index{1}, cfg.warmup});
}

namespace {

// The second-difference physics term over the window's samples that have both neighbours (u_hat
// `w` samples before the window, `e` after), its gradient added to du.
template <typename S, typename U, typename A>
double second_difference_term(const LossConfig& cfg, const U& ux, const A& a, Eigen::Index w,
                              Eigen::Index e, Mat<S>* du) {
  const Eigen::Index T = a.size();
  const Eigen::Index t0 = e > 0 ? 0 : 1, t1 = e > 0 ? T : T - 1;
  if (t1 <= t0) return 0;
  const S k = S(cfg.k), off = S(cfg.offset);
  const S g2 = S(2.0 * cfg.physics_weight / static_cast<double>(t1 - t0));
  double sum = 0;
  for (Eigen::Index t = t0; t < t1; ++t) {
    const Eigen::Index i = t + w;
    const S r = k * (ux(i + 1) - S(2) * ux(i) + ux(i - 1)) + off - a(t);
    sum += static_cast<double>(r) * static_cast<double>(r);
    if (du && cfg.physics_weight != 0) {
      const S g = g2 * r * k;
      (*du)(i + 1, 0) += g;
      (*du)(i, 0) -= S(2) * g;
      (*du)(i - 1, 0) += g;
    }
  }
  return sum / static_cast<double>(t1 - t0);
}

// The quarter car's physics term: H run from rest over all of u_hat, scored from the window's
// sample warmup - w on (where the start is forgotten), its gradient H^T of the residual.
template <typename S, typename U, typename A>
double vehicle_term(const LossConfig& cfg, const U& ux, const A& a, Eigen::Index w, Mat<S>* du) {
  const Eigen::Index T = a.size(), s0 = std::max<Eigen::Index>(0, cfg.warmup - w);
  if (s0 >= T) return 0;
  const Eigen::VectorXd y = cfg.vehicle->apply(ux.template cast<double>());
  Eigen::VectorXd r = Eigen::VectorXd::Zero(y.size());
  for (Eigen::Index t = s0; t < T; ++t)
    r(w + t) = cfg.k * y(w + t) + cfg.offset - static_cast<double>(a(t));
  const double mean = r.squaredNorm() / static_cast<double>(T - s0);
  if (du && cfg.physics_weight != 0) {
    r *= 2.0 * cfg.physics_weight * cfg.k / static_cast<double>(T - s0);
    du->col(0) += cfg.vehicle->adjoint(r).cast<S>();
  }
  return mean;
}

}  // namespace

template <typename S>
LossTerms window_loss(const Network<S>& enc, const Network<S>& dec, const LossConfig& cfg,
                      const Vec<S>& a_ext, Eigen::Index context, const Vec<S>& u,
                      const Vec<S>& mask, S* grad_enc, S* grad_dec) {
  const Eigen::Index T = u.size();
  const bool grad = grad_enc != nullptr;
  const auto a = a_ext.segment(context, T);
  // With enough context, u_hat is computed `e` samples beyond the window after it and `w`
  // before it, so that the decoder and the physics model see the profile around the window, as
  // in inference (otherwise the decoder's 'same' zero padding at the window's edges, and the
  // physics term over the interior samples only). The quarter car starts `w` samples early.
  const Eigen::Index rd = std::max(dec.receptive_half(), 1);
  const Eigen::Index e = context >= enc.receptive_half() + rd ? rd : 0;
  const Eigen::Index w =
      cfg.vehicle ? std::max(e, std::min(cfg.warmup, context - enc.receptive_half())) : e;
  // Per-thread tapes, reused from window to window.
  thread_local Tape<S> te, td;
  thread_local Mat<S> x;
  x = a_ext;
  enc.forward_rows(x, context - w, T + w + e, te);
  const auto ux = te.output.col(0);  // u_hat, w samples before the window and e after it
  const auto uh = ux.segment(w, T);
  dec.forward_rows(te.output, w, T, td);
  const auto ad = td.output.col(0);

  LossTerms L;
  Vec<S> eu = (uh - u).cwiseProduct(mask), ea = ad - a;
  L.profile = static_cast<double>(eu.squaredNorm()) / T;
  L.decoder = static_cast<double>(ea.squaredNorm()) / T;
  Mat<S> du = Mat<S>::Zero(T + w + e, 1);
  if (grad) du.col(0).segment(w, T) = eu * S(2.0 / T);  // mask^2 = mask
  if (grad && cfg.decoder_weight != 0) {
    Mat<S> dad = ea * S(2.0 * cfg.decoder_weight / T);
    du += dec.backward(td, dad, grad_dec);
  }
  if (cfg.vehicle)
    L.physics = vehicle_term<S>(cfg, ux, a, w, grad ? &du : nullptr);
  else
    L.physics = second_difference_term<S>(cfg, ux, a, w, e, grad ? &du : nullptr);
  if (grad) enc.backward(te, du, grad_enc);
  L.total = L.profile + cfg.decoder_weight * L.decoder + cfg.physics_weight * L.physics;
  return L;
}

template <typename S>
LossTerms window_loss(const Network<S>& enc, const Network<S>& dec, const LossConfig& cfg,
                      const Vec<S>& a, const Vec<S>& u, S* grad_enc, S* grad_dec) {
  return window_loss<S>(enc, dec, cfg, a, 0, u, Vec<S>::Ones(u.size()), grad_enc, grad_dec);
}

#define RTW_NN_WINDOW_LOSS(S)                                                                      \
  template LossTerms window_loss<S>(const Network<S>&, const Network<S>&, const LossConfig&,       \
                                    const Vec<S>&, const Vec<S>&, S*, S*);                         \
  template LossTerms window_loss<S>(const Network<S>&, const Network<S>&, const LossConfig&,       \
                                    const Vec<S>&, Eigen::Index, const Vec<S>&, const Vec<S>&, S*, \
                                    S*);
RTW_NN_WINDOW_LOSS(float)
RTW_NN_WINDOW_LOSS(double)

Eigen::Index TrainingSet::frames() const {
  Eigen::Index n = 0;
  for (const auto& r : recordings) n += r.target_end - r.target_begin;
  return n;
}

namespace {

struct Channels {
  Header header;
  std::string source;
  std::vector<double> a, u;
};

// Reads channel `input` (and `target` unless empty) of a time-domain stream.
Channels read_channels(const std::string& path, const std::string& input,
                       const std::string& target) {
  Input in(path);
  StreamReader reader(in);
  Channels c{reader.header(), reader.source(), {}, {}};
  const Header& h = c.header;
  const int ia = with_source(c.source, [&] { return h.channel_index(input); });
  const int iu =
      target.empty() ? -1 : with_source(c.source, [&] { return h.channel_index(target); });
  if (h.domain() != Domain::time)
    throw DataError(c.source,
                    "the stream is in the space domain; training needs time-domain data "
                    "(the physics term is d^2u/dt^2)");
  Frames block;
  while (Eigen::Index n = reader.read(block))
    for (Eigen::Index i = 0; i < n; ++i) {
      c.a.push_back(block(i, ia));
      if (iu >= 0) c.u.push_back(block(i, iu));
    }
  return c;
}

void add_recording(TrainingSet& set, const Header& h, const std::string& source, int ia, int iu,
                   Recording r) {
  if (set.recordings.empty()) {
    set.rate = h.rate();
    set.input_unit = h.units()[ia];
    set.target_unit = h.units()[iu];
  } else if (std::abs(h.rate() - set.rate) > 1e-9 * set.rate) {
    throw DataError(source, "rate " + format_number(h.rate()) + " differs from " +
                                format_number(set.rate) + " of " + set.recordings.front().source);
  }
  set.recordings.push_back(std::move(r));
}

}  // namespace

TrainingSet read_training_set(const std::vector<std::string>& files, const std::string& input,
                              const std::string& target) {
  return read_training_set(files, {}, input, target);
}

TrainingSet read_training_set(const std::vector<std::string>& files,
                              const std::vector<std::string>& journeys, const std::string& input,
                              const std::string& target) {
  if (!journeys.empty() && journeys.size() != files.size())
    throw UsageError("give one journey per training or validation file (" +
                     std::to_string(journeys.size()) + " journeys, " +
                     std::to_string(files.size()) + " files)");
  TrainingSet set;
  for (std::size_t f = 0; f < files.size(); ++f) {
    Channels t = read_channels(files[f], input, target);
    const Header& h = t.header;
    const int ia = h.channel_index(input), iu = h.channel_index(target);
    Recording r;
    r.source = t.source;
    if (journeys.empty()) {
      r.aba = std::move(t.a);
      r.profile = std::move(t.u);
      r.target_begin = 0;
      r.target_end = static_cast<Eigen::Index>(r.aba.size());
      add_recording(set, h, t.source, ia, iu, std::move(r));
      continue;
    }
    Channels j = read_channels(journeys[f], input, "");
    if (std::abs(j.header.rate() - h.rate()) > 1e-9 * h.rate())
      throw DataError(t.source, "rate differs from its journey " + j.source);
    // The target file is a part of the journey: its first frame at `start` on the journey's axis.
    const double at = (h.start() - j.header.start()) * h.rate();
    const auto begin = static_cast<Eigen::Index>(std::llround(at));
    const auto len = static_cast<Eigen::Index>(t.a.size());
    if (std::abs(at - static_cast<double>(begin)) > 1e-3 || begin < 0 ||
        begin + len > static_cast<Eigen::Index>(j.a.size()))
      throw DataError(t.source, "is not a part of the journey " + j.source + " (its start, " +
                                    format_number(h.start()) +
                                    " s, and length do not fall on the journey's frames)");
    for (Eigen::Index i = 0; i < len; ++i)
      if (std::abs(t.a[i] - j.a[begin + i]) > 1e-6 * (1 + std::abs(t.a[i])))
        throw DataError(t.source, "its " + input + " differs from the journey " + j.source +
                                      " at frame " + std::to_string(i) + ": another journey?");
    r.aba = std::move(j.a);
    r.profile.assign(r.aba.size(), 0.0);
    std::copy(t.u.begin(), t.u.end(), r.profile.begin() + begin);
    r.target_begin = begin;
    r.target_end = begin + len;
    add_recording(set, h, t.source, ia, iu, std::move(r));
  }
  return set;
}

void initialise(Network<float>& net, std::uint64_t& state) {
  for (auto& l : net.layers()) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(l.in) * l.kernel);
    auto draw = [&] { return static_cast<float>(bound * (2 * uniform01(state) - 1)); };
    for (Eigen::Index i = 0; i < l.w.size(); ++i) l.w.data()[i] = draw();
    for (Eigen::Index i = 0; i < l.b.size(); ++i) l.b(i) = draw();
  }
}

namespace {

// Normalised recordings; the ABA padded with `context` zeros each side.
struct Normalised {
  Eigen::Index context = 0;
  std::vector<Vec<float>> a, u, mask;
  std::vector<Eigen::Index> begin, end;  // target span
};

Normalised normalise(const Model& m, const TrainingSet& set, Eigen::Index context) {
  Normalised n;
  n.context = context;
  for (const auto& r : set.recordings) {
    const auto T = static_cast<Eigen::Index>(r.aba.size());
    Vec<float> a = Vec<float>::Zero(T + 2 * context), u = Vec<float>::Zero(T),
               mask = Vec<float>::Zero(T);
    for (Eigen::Index t = 0; t < T; ++t)
      a(context + t) = static_cast<float>((r.aba[t] - m.input.mean) / m.input.std);
    for (Eigen::Index t = r.target_begin; t < r.target_end; ++t) {
      u(t) = static_cast<float>((r.profile[t] - m.target.mean) / m.target.std);
      mask(t) = 1;
    }
    n.a.push_back(std::move(a));
    n.u.push_back(std::move(u));
    n.mask.push_back(std::move(mask));
    n.begin.push_back(r.target_begin);
    n.end.push_back(r.target_end);
  }
  return n;
}

void check_length(const TrainingSet& set, Eigen::Index window) {
  for (const auto& r : set.recordings)
    if (static_cast<Eigen::Index>(r.aba.size()) < window)
      throw DataError(r.source, "too little data: " + std::to_string(r.aba.size()) +
                                    " frames, less than one window of " + std::to_string(window) +
                                    " (use a smaller --window)");
}

Normalisation statistics(const TrainingSet& set, bool aba) {
  // Two passes in double: mean, then the (population) standard deviation; the profile where it
  // exists.
  auto each = [&](auto&& fn) {
    for (const auto& r : set.recordings)
      if (aba)
        for (double v : r.aba) fn(v);
      else
        for (Eigen::Index t = r.target_begin; t < r.target_end; ++t) fn(r.profile[t]);
  };
  double sum = 0;
  std::size_t n = 0;
  each([&](double v) { sum += v, ++n; });
  const double mean = sum / static_cast<double>(n);
  double ss = 0;
  each([&](double v) { ss += (v - mean) * (v - mean); });
  return {mean, std::sqrt(ss / static_cast<double>(n))};
}

struct WindowRef {
  std::size_t rec;
  Eigen::Index start;
};

// The first and last start of a window that lies in the recording and meets its target.
std::pair<Eigen::Index, Eigen::Index> start_range(const Normalised& n, std::size_t r,
                                                  Eigen::Index window) {
  const Eigen::Index T = n.u[r].size();
  const Eigen::Index lo = std::clamp<Eigen::Index>(n.begin[r] - window + 1, 0, T - window);
  const Eigen::Index hi = std::clamp<Eigen::Index>(n.end[r] - 1, 0, T - window);
  return {lo, std::max(lo, hi)};
}

// Windows tiling each target span (the last one ending with it), inside the recording.
std::vector<WindowRef> tiling(const Normalised& n, Eigen::Index window) {
  std::vector<WindowRef> w;
  for (std::size_t r = 0; r < n.u.size(); ++r) {
    const Eigen::Index T = n.u[r].size(), b = n.begin[r], e = n.end[r];
    auto at = [&](Eigen::Index s) { w.push_back({r, std::clamp<Eigen::Index>(s, 0, T - window)}); };
    Eigen::Index s = b;
    for (; s + window <= e; s += window) at(s);
    if (s < e) at(e - b >= window ? e - window : b - (window - (e - b)) / 2);
  }
  return w;
}

LossTerms window_of(const Model& m, const LossConfig& cfg, const Normalised& n, const WindowRef& w,
                    Eigen::Index window, float* ge, float* gd) {
  const Eigen::Index c = n.context;
  return window_loss<float>(m.encoder, m.decoder, cfg, n.a[w.rec].segment(w.start, window + 2 * c),
                            c, n.u[w.rec].segment(w.start, window),
                            n.mask[w.rec].segment(w.start, window), ge, gd);
}

LossTerms evaluate_windows(const Model& m, const Normalised& n, const std::vector<WindowRef>& w,
                           Eigen::Index window, int threads) {
  const LossConfig cfg = loss_config(m);
  std::vector<LossTerms> terms(w.size());
  parallel_for(w.size(), threads, [&](std::size_t i) {
    terms[i] = window_of(m, cfg, n, w[i], window, nullptr, nullptr);
  });
  LossTerms sum;
  for (const auto& t : terms) {
    sum.profile += t.profile, sum.decoder += t.decoder, sum.physics += t.physics;
    sum.total += t.total;
  }
  const double k = 1.0 / std::max<std::size_t>(1, w.size());
  return {sum.profile * k, sum.decoder * k, sum.physics * k, sum.total * k};
}

// The encoder's linear path: the Wiener filter normalised ABA -> normalised profile of the
// training targets (rtw-wiener's fit), as taps with lead segment / 2. The segment is halved until
// some target span holds one.
// Samples of a Welch segment of `seconds` (even), halved until some target span holds one.
int segment_for(const Normalised& n, double rate, double seconds) {
  Eigen::Index longest = 0;
  for (std::size_t r = 0; r < n.u.size(); ++r)
    longest = std::max(longest, n.end[r] - n.begin[r] - 2);
  int seg = std::max(8, static_cast<int>(std::llround(seconds * rate / 2)) * 2);
  while (seg > 8 && seg > longest) seg = std::max(8, seg / 4 * 2);
  if (seg > longest)
    throw DataError("too little target data for the linear paths: " + std::to_string(longest) +
                    " frames");
  return seg;
}

LinearPath<float> wiener_path(const Normalised& n, double rate, double seconds) {
  const int seg = segment_for(n, rate, seconds);
  wiener::CrossSpectra cs(wiener::WelchOptions{seg, seg / 2}, rate);
  for (std::size_t r = 0; r < n.u.size(); ++r) {
    const Eigen::Index b = n.begin[r], len = n.end[r] - b;
    if (len < seg) continue;
    cs.add(n.a[r].segment(n.context + b, len).cast<double>(),
           n.u[r].segment(b, len).cast<double>());
  }
  wiener::Response resp = wiener::fit(cs);
  resp.rate = rate;
  LinearPath<float> p;
  p.g = wiener::centred_taps(resp).cast<float>();
  p.lead = seg / 2;
  return p;
}

// The decoder's: the physics model's second difference (eq. 9) followed by the Wiener filter
// from that second difference of the encoder's linear estimate to the ABA (segment `seconds`):
// the decoder term of eq. 9 maps the encoder's output, u_hat, to the ABA, and this is its best
// linear map at the start. Fitting the flat response after the second difference, rather than
// profile -> ABA directly, keeps the FIR's leakage small (the direct response's gain grows by
// 10^6 over the band; README, row (g)).
LinearPath<float> physics_path(const Normalised& n, const LinearPath<float>& encoder,
                               const Model& m, double rate, double seconds) {
  const double k = second_difference_gain(m), offset = -m.input.mean / m.input.std;
  const int seg = segment_for(n, rate, seconds);
  wiener::CrossSpectra cs(wiener::WelchOptions{seg, seg / 2}, rate);
  for (std::size_t r = 0; r < n.u.size(); ++r) {
    const Eigen::Index b = n.begin[r] + 1, len = n.end[r] - n.begin[r] - 2;
    if (len < seg) continue;
    const Vec<float> u = encoder.apply(Mat<float>(n.a[r]), n.context + b - 1, len + 2);
    Eigen::VectorXd d2(len);
    for (Eigen::Index t = 0; t < len; ++t) d2(t) = k * (double(u(t + 2)) - 2.0 * u(t + 1) + u(t));
    cs.add(d2, n.a[r].segment(n.context + b, len).cast<double>());
  }
  wiener::Response resp = wiener::fit(cs);
  const Eigen::VectorXd w = wiener::centred_taps(resp);
  LinearPath<float> p;
  p.g = Vec<float>::Zero(w.size() + 2);
  for (Eigen::Index j = 0; j < w.size(); ++j)
    for (int d = 0; d < 3; ++d) p.g(j + d) += static_cast<float>(w(j) * k * (d == 1 ? -2.0 : 1.0));
  p.lead = seg / 2 + 1;
  p.bias = static_cast<float>(offset);
  return p;
}

// The residual starts at zero: the last layer's weights and bias.
void zero_last_layer(Network<float>& net) {
  net.layers().back().w.setZero();
  net.layers().back().b.setZero();
}

}  // namespace

LossTerms evaluate(const Model& model, const TrainingSet& set, Eigen::Index window, int threads) {
  check_length(set, window);
  Normalised n = normalise(model, set, context_before(model, loss_config(model)));
  return evaluate_windows(model, n, tiling(n, window), window, threads);
}

void train(Model& model, const TrainingSet& train_set, const TrainingSet& val_set,
           const TrainOptions& o, const std::function<void(const EpochReport&)>& on_epoch) {
  check_length(train_set, o.window);
  check_length(val_set, o.window);
  model.rate = train_set.rate;
  model.input_unit = train_set.input_unit;
  model.target_unit = train_set.target_unit;
  model.input = statistics(train_set, true);
  model.target = statistics(train_set, false);
  if (!(model.input.std > 0) || !(model.target.std > 0))
    throw DataError(train_set.recordings.front().source,
                    "a training channel is constant (zero standard deviation)");
  const LossConfig cfg = loss_config(model);

  std::uint64_t rng = o.seed;
  initialise(model.encoder, rng);
  initialise(model.decoder, rng);
  if (o.linear == "wiener") {
    const Normalised n0 = normalise(model, train_set, 0);
    model.encoder.set_linear(wiener_path(n0, model.rate, o.linear_segment));
    model.decoder.set_linear(
        physics_path(n0, model.encoder.linear(), model, model.rate, o.decoder_segment));
    zero_last_layer(model.encoder);
    zero_last_layer(model.decoder);
  }
  // The whole journey around a window: what the encoder, and the decoder and the physics model
  // after it, depend on.
  const Eigen::Index context = context_before(model, cfg);
  const Normalised tr = normalise(model, train_set, context),
                   va = normalise(model, val_set, context);
  const auto val_windows = tiling(va, o.window);

  const Eigen::Index ne = model.encoder.parameter_count(), P = model.parameter_count();
  std::vector<float> params(P), m1(P, 0.f), m2(P, 0.f), best(P), step_scale(P, 1.f);
  auto pull = [&] {
    model.encoder.get_parameters(params.data());
    model.decoder.get_parameters(params.data() + ne);
  };
  auto push = [&](const std::vector<float>& p) {
    model.encoder.set_parameters(p.data());
    model.decoder.set_parameters(p.data() + ne);
  };
  pull();
  best = params;
  // The linear paths' steps relative to their scale (TrainOptions::linear_lr).
  auto scale_path = [&](const Network<float>& net, Eigen::Index end) {
    if (!net.has_linear()) return;
    const float s = static_cast<float>(o.linear_lr) * net.linear().g.cwiseAbs().maxCoeff();
    for (Eigen::Index j = end - net.linear().taps() - 1; j < end; ++j) step_scale[j] = s;
  };
  scale_path(model.encoder, ne);
  scale_path(model.decoder, P);

  // Window starts are drawn uniformly over all starts of a window that meets a target.
  std::vector<Eigen::Index> starts_before(tr.u.size() + 1, 0);
  for (std::size_t r = 0; r < tr.u.size(); ++r) {
    const auto [lo, hi] = start_range(tr, r, o.window);
    starts_before[r + 1] = starts_before[r] + (hi - lo + 1);
  }
  const auto batches = std::max<Eigen::Index>(
      1, (train_set.frames() + o.window * o.batch / 2) / (o.window * o.batch));

  // One gradient per window of the batch: refused before it is allocated if over 1 GiB.
  if (static_cast<double>(P) * o.batch * sizeof(float) > double(1 << 30))
    throw UsageError("--batch " + std::to_string(o.batch) + " with " + std::to_string(P) +
                     " parameters needs more than 1 GiB of gradients (lower --batch)");
  std::vector<float> grads(static_cast<std::size_t>(P) * o.batch);
  std::vector<LossTerms> terms(o.batch);
  std::vector<WindowRef> picked(o.batch);
  // The untrained twin (with linear paths: the linear one) is the first candidate.
  double best_val = o.linear == "wiener"
                        ? evaluate_windows(model, va, val_windows, o.window, o.threads).total
                        : std::numeric_limits<double>::infinity();
  int bad_epochs = 0, best_epoch = 0;
  long step = 0;
  const double b1 = 0.9, b2 = 0.999, eps = 1e-8;
  for (int epoch = 1; epoch <= o.epochs; ++epoch) {
    auto t0 = std::chrono::steady_clock::now();
    LossTerms sum;
    for (Eigen::Index b = 0; b < batches; ++b) {
      for (auto& p : picked) {
        const auto r = static_cast<Eigen::Index>(next_random(rng) % starts_before.back());
        std::size_t rec = std::upper_bound(starts_before.begin(), starts_before.end(), r) -
                          starts_before.begin() - 1;
        p = {rec, start_range(tr, rec, o.window).first + r - starts_before[rec]};
      }
      std::fill(grads.begin(), grads.end(), 0.f);
      parallel_for(o.batch, o.threads, [&](std::size_t i) {
        float* g = grads.data() + i * P;
        terms[i] = window_of(model, cfg, tr, picked[i], o.window, g, g + ne);
      });
      // Fixed reduction order: window 0, 1, ... whatever thread computed them.
      for (int i = 1; i < o.batch; ++i) {
        const float* g = grads.data() + static_cast<std::size_t>(i) * P;
        for (Eigen::Index j = 0; j < P; ++j) grads[j] += g[j];
      }
      for (const auto& t : terms) {
        sum.profile += t.profile, sum.decoder += t.decoder, sum.physics += t.physics;
        sum.total += t.total;
      }
      // Adam.
      ++step;
      const double c1 = 1 - std::pow(b1, step), c2 = 1 - std::pow(b2, step);
      const float lr_t = static_cast<float>(o.lr * std::sqrt(c2) / c1);
      const float inv_batch = 1.0f / static_cast<float>(o.batch);
      for (Eigen::Index j = 0; j < P; ++j) {
        const float g = grads[j] * inv_batch;
        m1[j] = float(b1) * m1[j] + float(1 - b1) * g;
        m2[j] = float(b2) * m2[j] + float(1 - b2) * g * g;
        params[j] -= step_scale[j] * lr_t * m1[j] / (std::sqrt(m2[j]) + float(eps * std::sqrt(c2)));
      }
      push(params);
    }
    const double k = 1.0 / static_cast<double>(batches * o.batch);
    EpochReport rep;
    rep.epoch = epoch;
    rep.train = {sum.profile * k, sum.decoder * k, sum.physics * k, sum.total * k};
    rep.val = evaluate_windows(model, va, val_windows, o.window, o.threads);
    if (!std::isfinite(rep.train.total) || !std::isfinite(rep.val.total))
      throw DataError(train_set.recordings.front().source,
                      "training diverged at epoch " + std::to_string(epoch) +
                          " (the loss is not finite); try a smaller --lr");
    rep.best = rep.val.total < best_val;
    if (rep.best) {
      best_val = rep.val.total;
      best = params;
      best_epoch = epoch;
      bad_epochs = 0;
    } else {
      ++bad_epochs;
    }
    rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (on_epoch) on_epoch(rep);
    if (o.patience > 0 && bad_epochs >= o.patience) break;
  }
  push(best);
  model.info.emplace_back("best_epoch", std::to_string(best_epoch));
  model.info.emplace_back("val_loss", format_number(best_val));
}

}  // namespace rtw::nn
