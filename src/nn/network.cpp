// The 1-D convolutional networks: forward pass and gradients (rtw/nn/network.hpp).
#include "rtw/nn/network.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include <atomic>

#include "conv_avx2.hpp"
#include "rtw/dsp/fft.hpp"

namespace rtw::nn {

namespace {

// Rows [t0, t0 + n) of the im2col matrix into the first n rows of col (which has >= n rows):
// col(i, c*k + j) = x(t0 + i + s, c) with s = (j - (k-1)/2) * dilation, zero outside [0, T)
// ('same' zero padding).
template <typename S>
void im2col_rows(const Mat<S>& x, int kernel, int dilation, Eigen::Index t0, Eigen::Index n,
                 Mat<S>& col) {
  const Eigen::Index T = x.rows(), C = x.cols();
  const int mid = (kernel - 1) / 2;
  for (Eigen::Index c = 0; c < C; ++c)
    for (int j = 0; j < kernel; ++j) {
      const Eigen::Index s = static_cast<Eigen::Index>(j - mid) * dilation;
      auto dst = col.col(c * kernel + j).head(n);
      const Eigen::Index lo = std::clamp<Eigen::Index>(-s - t0, 0, n);
      const Eigen::Index hi = std::max(lo, std::clamp<Eigen::Index>(T - s - t0, 0, n));
      dst.head(lo).setZero();
      if (hi > lo) dst.segment(lo, hi - lo) = x.col(c).segment(t0 + lo + s, hi - lo);
      dst.tail(n - hi).setZero();
    }
}

}  // namespace

namespace {
std::atomic<bool> g_simd{true};
}  // namespace

bool simd_forward() {
  return g_simd && detail::avx2_available();
}
void set_simd_forward(bool on) {
  g_simd = on;
}

template <typename S>
void im2col(const Mat<S>& x, int kernel, int dilation, Mat<S>& col) {
  col.resize(x.rows(), x.cols() * kernel);
  im2col_rows(x, kernel, dilation, 0, x.rows(), col);
}

namespace {

template <typename S>
S gelu(S z) {
  return S(0.5) * z * (S(1) + std::erf(z * S(std::numbers::sqrt2 / 2)));
}

// act'(z)
template <typename S>
S derivative(Activation a, S z) {
  switch (a) {
    case Activation::tanh: {
      S y = std::tanh(z);
      return S(1) - y * y;
    }
    case Activation::relu:
      return z > S(0) ? S(1) : S(0);
    case Activation::elu:
      return z > S(0) ? S(1) : std::exp(z);
    case Activation::gelu: {
      const S cdf = S(0.5) * (S(1) + std::erf(z * S(std::numbers::sqrt2 / 2)));
      const S pdf =
          std::exp(S(-0.5) * z * z) * S(0.5 * std::numbers::inv_sqrtpi * std::numbers::sqrt2);
      return cdf + z * pdf;
    }
    case Activation::linear:
      break;
  }
  return S(1);
}

}  // namespace

template <typename S>
void activate(Activation a, const Mat<S>& pre, Mat<S>& out) {
  if constexpr (std::is_same_v<S, float>) {
    if (a == Activation::tanh && simd_forward()) {
      out.resize(pre.rows(), pre.cols());
      detail::tanh_avx2(pre.data(), out.data(), pre.size());
      return;
    }
  }
  switch (a) {
    case Activation::tanh:
      out = pre.array().tanh().matrix();
      return;
    case Activation::relu:
      out = pre.cwiseMax(S(0));
      return;
    case Activation::elu:
      out = pre.unaryExpr([](S z) { return z > S(0) ? z : std::expm1(z); });
      return;
    case Activation::gelu:
      out = pre.unaryExpr([](S z) { return gelu(z); });
      return;
    case Activation::linear:
      out = pre;
      return;
  }
}

// Scratch matrices reused by each thread (the pool's threads persist), so that a training
// step does not allocate and fault in fresh pages for every window.
template <typename S>
struct Scratch {
  Mat<S> col, dcol, dz, tpre;
  std::vector<S> padded_buf, wide_buf;
};

template <typename S>
Scratch<S>& scratch() {
  thread_local Scratch<S> s;
  return s;
}

template <typename S>
void conv_forward_into(const Conv1d<S>& layer, const Mat<S>& x, Mat<S>& pre, Mat<S>& out) {
  if constexpr (std::is_same_v<S, float>) {
    if (simd_forward()) {
      // Direct convolution over a zero-padded copy; rows rounded up to the kernel's 16. The
      // buffers only grow (std::vector keeps its capacity), so layers of different widths do
      // not reallocate.
      Scratch<S>& sc = scratch<S>();
      const Eigen::Index T = x.rows(), pad = layer.half(), rows = (T + 15) / 16 * 16;
      const Eigen::Index ld = rows + 2 * pad;
      sc.padded_buf.resize(static_cast<std::size_t>(ld * x.cols()));
      sc.wide_buf.resize(static_cast<std::size_t>(rows * layer.out));
      Eigen::Map<Mat<S>> padded(sc.padded_buf.data(), ld, x.cols());
      Eigen::Map<Mat<S>> wide(sc.wide_buf.data(), rows, layer.out);
      padded.topRows(pad).setZero();
      padded.middleRows(pad, T) = x;
      padded.bottomRows(rows + pad - T).setZero();
      detail::conv_forward_avx2(padded.data(), ld, rows, layer.in, layer.kernel, layer.dilation,
                                layer.w.data(), layer.out, layer.b.data(), wide.data(), rows);
      pre = wide.topRows(T);
      activate(layer.act, pre, out);
      return;
    }
  }
  // Tiles of rows keep the im2col matrix in cache; each tile is one matrix product.
  constexpr Eigen::Index kTile = 512;
  Mat<S>& col = scratch<S>().col;
  const Eigen::Index T = x.rows(), width = x.cols() * layer.kernel;
  if (col.rows() < std::min(T, kTile) || col.cols() != width) col.resize(std::min(T, kTile), width);
  pre.resize(T, layer.out);
  for (Eigen::Index t0 = 0; t0 < T; t0 += kTile) {
    const Eigen::Index n = std::min(kTile, T - t0);
    im2col_rows(x, layer.kernel, layer.dilation, t0, n, col);
    pre.middleRows(t0, n).noalias() = col.topRows(n) * layer.w.transpose();
  }
  pre.rowwise() += layer.b.transpose();
  activate(layer.act, pre, out);
}

template <typename S>
Mat<S> conv_forward(const Conv1d<S>& layer, const Mat<S>& x, Mat<S>* pre) {
  Mat<S> z, y;
  conv_forward_into(layer, x, z, y);
  if (pre) *pre = std::move(z);
  return y;
}

template <typename S>
void conv_backward_into(const Conv1d<S>& layer, const Mat<S>& x, const Mat<S>& pre,
                        const Mat<S>& dout, Mat<S>& dw, Vec<S>& db, Mat<S>& dx) {
  Scratch<S>& sc = scratch<S>();
  Mat<S>& dz = sc.dz;
  dz = dout;
  bool simd = false;
  if constexpr (std::is_same_v<S, float>) simd = simd_forward();
  if (layer.act == Activation::tanh && simd) {
    activate(layer.act, pre, sc.dcol);  // tanh(z) by the vector kernel; tanh' = 1 - tanh^2
    dz.array() *= S(1) - sc.dcol.array().square();
  } else if (layer.act != Activation::linear) {
    dz.array() *= pre.unaryExpr([&](S z) { return derivative(layer.act, z); }).array();
  }
  db.noalias() += dz.colwise().sum().transpose();
  const Eigen::Index T = x.rows(), width = x.cols() * layer.kernel;
  if (simd) {
    // dL/dw by the vector kernel over a zero-padded x and a dz padded with zero rows.
    const Eigen::Index pad = layer.half(), rows = (T + 15) / 16 * 16, ld = rows + 2 * pad;
    sc.padded_buf.resize(static_cast<std::size_t>(ld * x.cols()));
    Eigen::Map<Mat<S>> padded(sc.padded_buf.data(), ld, x.cols());
    padded.topRows(pad).setZero();
    padded.middleRows(pad, T) = x;
    padded.bottomRows(rows + pad - T).setZero();
    sc.wide_buf.resize(static_cast<std::size_t>(rows * layer.out));
    Eigen::Map<Mat<S>> dzp(sc.wide_buf.data(), rows, layer.out);
    dzp.topRows(T) = dz;
    dzp.bottomRows(rows - T).setZero();
    if constexpr (std::is_same_v<S, float>)
      detail::conv_wgrad_avx2(padded.data(), ld, rows, layer.in, layer.kernel, layer.dilation,
                              dzp.data(), rows, layer.out, dw.data());
  } else {
    // dL/dw = dz^T * im2col(x), accumulated over tiles of rows that stay in cache.
    constexpr Eigen::Index kTile = 512;
    if (sc.col.rows() < std::min(T, kTile) || sc.col.cols() != width)
      sc.col.resize(std::min(T, kTile), width);
    for (Eigen::Index t0 = 0; t0 < T; t0 += kTile) {
      const Eigen::Index n = std::min(kTile, T - t0);
      im2col_rows(x, layer.kernel, layer.dilation, t0, n, sc.col);
      dw.noalias() += dz.middleRows(t0, n).transpose() * sc.col.topRows(n);
    }
  }
  if (simd) {
    // dL/dx is the transposed convolution of dz: a 'same' convolution with the kernel flipped
    // and in/out swapped, w'(c, o, k-1-j) = w(o, c, j), done by the forward kernel.
    Conv1d<S> t;
    t.in = layer.out, t.out = layer.in, t.kernel = layer.kernel, t.dilation = layer.dilation;
    t.w.resize(layer.in, static_cast<Eigen::Index>(layer.out) * layer.kernel);
    for (int o = 0; o < layer.out; ++o)
      for (int c = 0; c < layer.in; ++c)
        for (int j = 0; j < layer.kernel; ++j)
          t.w(c, o * layer.kernel + (layer.kernel - 1 - j)) = layer.w(o, c * layer.kernel + j);
    t.b = Vec<S>::Zero(layer.in);
    conv_forward_into(t, dz, sc.tpre, dx);
    return;
  }
  sc.dcol.resize(T, width);
  sc.dcol.noalias() = dz * layer.w;
  // col2im: the adjoint of the shifted copies.
  const int mid = (layer.kernel - 1) / 2;
  dx.setZero(T, x.cols());
  for (Eigen::Index c = 0; c < x.cols(); ++c)
    for (int j = 0; j < layer.kernel; ++j) {
      const Eigen::Index s = static_cast<Eigen::Index>(j - mid) * layer.dilation;
      const Eigen::Index lo = std::clamp<Eigen::Index>(-s, 0, T);
      const Eigen::Index hi = std::clamp<Eigen::Index>(T - s, 0, T);
      if (hi > lo)
        dx.col(c).segment(lo + s, hi - lo) +=
            sc.dcol.col(c * layer.kernel + j).segment(lo, hi - lo);
    }
}

template <typename S>
Mat<S> conv_backward(const Conv1d<S>& layer, const Mat<S>& x, const Mat<S>& pre, const Mat<S>& dout,
                     Mat<S>& dw, Vec<S>& db) {
  Mat<S> dx;
  conv_backward_into(layer, x, pre, dout, dw, db, dx);
  return dx;
}

template <typename S>
Network<S>::Network(int in_channels, const std::vector<LayerSpec>& specs, Activation act)
    : in_channels_(in_channels), act_(act), specs_(specs) {
  int in = in_channels;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    Conv1d<S> l;
    l.in = in;
    l.out = specs[i].channels;
    l.kernel = specs[i].kernel;
    l.dilation = specs[i].dilation;
    l.act = i + 1 == specs.size() ? Activation::linear : act;
    l.w = Mat<S>::Zero(l.out, static_cast<Eigen::Index>(l.in) * l.kernel);
    l.b = Vec<S>::Zero(l.out);
    layers_.push_back(std::move(l));
    in = specs[i].channels;
  }
}

template <typename S>
Eigen::Index Network<S>::parameter_count() const {
  Eigen::Index n = 0;
  for (const auto& l : layers_) n += l.parameter_count();
  if (has_linear()) n += linear_.taps() + 1;
  return n;
}

template <typename S>
int Network<S>::stack_half() const {
  int r = 0;
  for (const auto& l : layers_) r += l.half();
  return r;
}

template <typename S>
int Network<S>::receptive_half() const {
  const int r = stack_half();
  return has_linear() ? std::max({r, linear_.left(), linear_.right()}) : r;
}

template <typename S>
void Network<S>::set_linear(LinearPath<S> path) {
  if (path.taps() < 1 || path.lead < 0 || path.lead >= path.taps() || in_channels_ != 1)
    throw std::invalid_argument("a linear path needs taps, 0 <= lead < taps, one input channel");
  linear_ = std::move(path);
}

template <typename S>
void Network<S>::get_parameters(S* dst) const {
  for (const auto& l : layers_) {
    // Row-major (out, in*kernel) = PyTorch's (out, in, kernel).
    for (Eigen::Index o = 0; o < l.w.rows(); ++o)
      for (Eigen::Index c = 0; c < l.w.cols(); ++c) *dst++ = l.w(o, c);
    for (Eigen::Index o = 0; o < l.b.size(); ++o) *dst++ = l.b(o);
  }
  if (has_linear()) {
    for (Eigen::Index j = 0; j < linear_.g.size(); ++j) *dst++ = linear_.g(j);
    *dst++ = linear_.bias;
  }
}

template <typename S>
void Network<S>::set_parameters(const S* src) {
  for (auto& l : layers_) {
    for (Eigen::Index o = 0; o < l.w.rows(); ++o)
      for (Eigen::Index c = 0; c < l.w.cols(); ++c) l.w(o, c) = *src++;
    for (Eigen::Index o = 0; o < l.b.size(); ++o) l.b(o) = *src++;
  }
  if (has_linear()) {
    for (Eigen::Index j = 0; j < linear_.g.size(); ++j) linear_.g(j) = *src++;
    linear_.bias = *src++;
  }
}

namespace {

// Paths longer than this run by FFT.
constexpr int kDirectTaps = 64;

// x rows [begin, begin + len) of column 0, zero outside [0, x.rows()), into a row of `size`
// samples (zero beyond len).
template <typename S>
Vec<S> padded_row(const Mat<S>& x, Eigen::Index begin, Eigen::Index len, int size) {
  Vec<S> r = Vec<S>::Zero(size);
  const Eigen::Index lo = std::max<Eigen::Index>(0, -begin);
  const Eigen::Index hi = std::min<Eigen::Index>(len, x.rows() - begin);
  for (Eigen::Index i = lo; i < hi; ++i) r[i] = x(begin + i, 0);
  return r;
}

// Real input: OpenCV's packed (CCS) spectrum (dsp/fft.hpp says why OpenCV's).
template <typename S>
Vec<S> spectrum(const Vec<S>& row) {
  return dsp::cv_packed_rfft(row, static_cast<int>(row.size()));
}

// The spectrum of a path's taps at DFT size `size`, remembered per thread for the last few
// (path, size) pairs and recomputed when the taps changed: inference computes it once, not per
// chunk, and training once per step and thread.
template <typename S>
const Vec<S>& taps_spectrum(const LinearPath<S>& p, int size) {
  struct Entry {
    const void* owner;
    int size;
    Vec<S> g;
    Vec<S> spectrum;
  };
  thread_local std::vector<Entry> cache;
  for (auto& e : cache)
    if (e.owner == &p && e.size == size && e.g.size() == p.g.size()) {
      if (e.g != p.g) {
        e.g = p.g;
        e.spectrum = dsp::cv_packed_rfft(p.g, size);
      }
      return e.spectrum;
    }
  if (cache.size() >= 8) cache.erase(cache.begin());
  cache.push_back({&p, size, p.g, dsp::cv_packed_rfft(p.g, size)});
  return cache.back().spectrum;
}

}  // namespace

template <typename S>
Vec<S> LinearPath<S>::apply(const Mat<S>& x, Eigen::Index off, Eigen::Index n) const {
  Vec<S> y = Vec<S>::Constant(n, bias);
  const int K = taps();
  if (K <= kDirectTaps) {
    const Eigen::Index T = x.rows();
    for (Eigen::Index i = 0; i < n; ++i) {
      S acc = 0;
      for (int j = 0; j < K; ++j) {
        const Eigen::Index t = off + i + lead - j;
        if (t >= 0 && t < T) acc += g(j) * x(t, 0);
      }
      y(i) += acc;
    }
    return y;
  }
  // Linear convolution of the input slice xs = x[off - left, off + n + right) with g; its
  // samples K-1 .. K-1+n-1 are the outputs (no circular wrap reaches them).
  const Eigen::Index M = n + K - 1;
  const int N = dsp::cv_fast_size(static_cast<int>(M));
  const Vec<S> full = dsp::cv_packed_irfft(dsp::cv_packed_multiply(
      spectrum<S>(padded_row(x, off - left(), M, N)), taps_spectrum(*this, N)));
  for (Eigen::Index i = 0; i < n; ++i) y(i) += full[i + K - 1];
  return y;
}

template <typename S>
void LinearPath<S>::backward(const Mat<S>& x, Eigen::Index off, const Vec<S>& dy, S* grad,
                             Mat<S>* dx) const {
  const int K = taps();
  const Eigen::Index n = dy.size(), T = x.rows();
  grad[K] += dy.sum();
  if (K <= kDirectTaps) {
    for (Eigen::Index i = 0; i < n; ++i)
      for (int j = 0; j < K; ++j) {
        const Eigen::Index t = off + i + lead - j;
        if (t < 0 || t >= T) continue;
        grad[j] += dy(i) * x(t, 0);
        if (dx) (*dx)(t, 0) += dy(i) * g(j);
      }
    return;
  }
  // With D = dy placed at K-1 .. K-1+n-1: dL/dg[j] = sum_m D[m] xs[m - j] (a correlation,
  // D * conj(X) in frequency) and dL/dxs[k] = sum_m D[m] g[m - k] (D * conj(G)).
  const Eigen::Index M = n + K - 1;
  const int N = dsp::cv_fast_size(static_cast<int>(M));
  Vec<S> d = Vec<S>::Zero(N);
  d.segment(K - 1, n) = dy;
  const Vec<S> D = spectrum<S>(d);
  const Vec<S> dg = dsp::cv_packed_irfft(
      dsp::cv_packed_multiply(D, spectrum<S>(padded_row(x, off - left(), M, N)), true));
  for (int j = 0; j < K; ++j) grad[j] += dg[j];
  if (!dx) return;
  const Vec<S> dxs =
      dsp::cv_packed_irfft(dsp::cv_packed_multiply(D, taps_spectrum(*this, N), true));
  const Eigen::Index begin = off - left();
  for (Eigen::Index k = 0; k < M; ++k) {
    const Eigen::Index t = begin + k;
    if (t >= 0 && t < T) (*dx)(t, 0) += dxs[k];
  }
}

template <typename S>
Mat<S> Network<S>::forward(const Mat<S>& x) const {
  // A per-thread tape: each layer's buffers keep their shape from call to call, so nothing is
  // reallocated (and no fresh pages are faulted in) per call.
  thread_local Tape<S> tape;
  forward(x, tape);
  return tape.output;
}

template <typename S>
Mat<S> Network<S>::forward_rows(const Mat<S>& x, Eigen::Index off, Eigen::Index n) const {
  thread_local Tape<S> tape;
  forward_rows(x, off, n, tape);
  return tape.output;
}

template <typename S>
void Network<S>::forward(const Mat<S>& x, Tape<S>& tape) const {
  forward_rows(x, 0, x.rows(), tape);
}

template <typename S>
void Network<S>::forward_rows(const Mat<S>& x, Eigen::Index off, Eigen::Index n,
                              Tape<S>& tape) const {
  const std::size_t L = layers_.size();
  const Eigen::Index T = x.rows(), h = stack_half();
  const Eigen::Index b = std::max<Eigen::Index>(0, off - h), e = std::min(T, off + n + h);
  tape.rows = T, tape.off = off, tape.n = n, tape.stack_begin = b;
  tape.inputs.resize(L);
  tape.pre.resize(L);
  if (b == 0 && e == T)
    tape.inputs[0] = x;
  else
    tape.inputs[0] = x.middleRows(b, e - b);
  for (std::size_t i = 0; i < L; ++i)
    conv_forward_into(layers_[i], tape.inputs[i], tape.pre[i],
                      i + 1 < L ? tape.inputs[i + 1] : tape.output);
  if (off != b || n != e - b) {
    Mat<S> rows = tape.output.middleRows(off - b, n);
    tape.output.swap(rows);
  }
  if (has_linear()) {
    tape.x = x;
    tape.output.col(0) += linear_.apply(x, off, n);
  }
}

template <typename S>
Mat<S> Network<S>::backward(const Tape<S>& tape, const Mat<S>& dout, S* grad) const {
  // Offsets of each layer's parameters in the flat vector.
  std::vector<Eigen::Index> offset(layers_.size() + 1, 0);
  for (std::size_t i = 0; i < layers_.size(); ++i)
    offset[i + 1] = offset[i] + layers_[i].parameter_count();
  const Eigen::Index rows = tape.inputs[0].rows();
  Mat<S> d, dx;
  if (rows == tape.n) {
    d = dout;
  } else {
    d = Mat<S>::Zero(rows, dout.cols());
    d.middleRows(tape.off - tape.stack_begin, tape.n) = dout;
  }
  for (std::size_t k = layers_.size(); k-- > 0;) {
    const auto& l = layers_[k];
    Mat<S> dw = Mat<S>::Zero(l.w.rows(), l.w.cols());
    Vec<S> db = Vec<S>::Zero(l.b.size());
    conv_backward_into(l, tape.inputs[k], tape.pre[k], d, dw, db, dx);
    d.swap(dx);
    S* g = grad + offset[k];
    for (Eigen::Index o = 0; o < dw.rows(); ++o)
      for (Eigen::Index c = 0; c < dw.cols(); ++c) *g++ += dw(o, c);
    for (Eigen::Index o = 0; o < db.size(); ++o) *g++ += db(o);
  }
  if (rows != tape.rows) {
    Mat<S> full = Mat<S>::Zero(tape.rows, d.cols());
    full.middleRows(tape.stack_begin, rows) = d;
    d.swap(full);
  }
  if (has_linear()) linear_.backward(tape.x, tape.off, dout.col(0), grad + offset.back(), &d);
  return d;
}

#define RTW_NN_INSTANTIATE(S)                                                                     \
  template void im2col<S>(const Mat<S>&, int, int, Mat<S>&);                                      \
  template Mat<S> conv_forward<S>(const Conv1d<S>&, const Mat<S>&, Mat<S>*);                      \
  template Mat<S> conv_backward<S>(const Conv1d<S>&, const Mat<S>&, const Mat<S>&, const Mat<S>&, \
                                   Mat<S>&, Vec<S>&);                                             \
  template void activate<S>(Activation, const Mat<S>&, Mat<S>&);                                  \
  template struct LinearPath<S>;                                                                  \
  template class Network<S>;
RTW_NN_INSTANTIATE(float)
RTW_NN_INSTANTIATE(double)

}  // namespace rtw::nn
