// Interpolation and the mapping between the time and the space domain (rtw/dsp/domain.hpp).
#include "rtw/dsp/domain.hpp"

#include <algorithm>
#include <cmath>

#include "rtw/error.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::dsp {

Interp parse_interp(const std::string& name) {
  if (name == "linear") return Interp::linear;
  if (name == "cubic") return Interp::cubic;
  throw UsageError("--interp must be linear or cubic, not '" + name + "'");
}

namespace detail {

Eigen::VectorXd spline_m(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  const Eigen::Index n = x.size();
  Eigen::VectorXd m = Eigen::VectorXd::Zero(n);
  if (n < 3) return m;
  Eigen::VectorXd h = x.tail(n - 1) - x.head(n - 1);
  if (n == 3) {
    // One parabola through the three points: constant second derivative.
    const double d0 = (y(1) - y(0)) / h(0), d1 = (y(2) - y(1)) / h(1);
    m.setConstant(2 * (d1 - d0) / (h(0) + h(1)));
    return m;
  }
  // Unknowns M1..M_{n-2}; M0 and M_{n-1} eliminated with the not-a-knot conditions.
  const Eigen::Index k = n - 2;
  Eigen::VectorXd lo(k), di(k), up(k), r(k);
  for (Eigen::Index i = 1; i <= k; ++i) {
    lo(i - 1) = h(i - 1);
    di(i - 1) = 2 * (h(i - 1) + h(i));
    up(i - 1) = h(i);
    r(i - 1) = 6 * ((y(i + 1) - y(i)) / h(i) - (y(i) - y(i - 1)) / h(i - 1));
  }
  // M0 = ((h0 + h1) M1 - h0 M2) / h1
  di(0) += h(0) * (h(0) + h(1)) / h(1);
  up(0) -= h(0) * h(0) / h(1);
  // M_{n-1} = ((h_{n-3} + h_{n-2}) M_{n-2} - h_{n-2} M_{n-3}) / h_{n-3}
  const double ha = h(n - 3), hb = h(n - 2);
  di(k - 1) += hb * (ha + hb) / ha;
  lo(k - 1) -= hb * hb / ha;
  if (k == 1) {
    m(1) = r(0) / di(0);
  } else {
    // Thomas algorithm.
    for (Eigen::Index i = 1; i < k; ++i) {
      const double w = lo(i) / di(i - 1);
      di(i) -= w * up(i - 1);
      r(i) -= w * r(i - 1);
    }
    m(k) = r(k - 1) / di(k - 1);
    for (Eigen::Index i = k - 2; i >= 0; --i) m(i + 1) = (r(i) - up(i) * m(i + 2)) / di(i);
  }
  m(0) = ((h(0) + h(1)) * m(1) - h(0) * m(2)) / h(1);
  m(n - 1) = ((ha + hb) * m(n - 2) - hb * m(n - 3)) / ha;
  return m;
}

}  // namespace detail

Eigen::MatrixXd interpolate(Eigen::Ref<const Eigen::VectorXd> x,
                            Eigen::Ref<const Eigen::MatrixXd> y,
                            Eigen::Ref<const Eigen::VectorXd> xq, Interp interp) {
  const Eigen::Index n = x.size();
  if (n < 2) throw DataError("interpolation needs at least two samples");
  Eigen::MatrixXd out(xq.size(), y.cols());
  std::vector<Eigen::VectorXd> m;
  if (interp == Interp::cubic)
    for (Eigen::Index c = 0; c < y.cols(); ++c) m.push_back(detail::spline_m(x, y.col(c)));
  Eigen::Index j = 0;
  for (Eigen::Index q = 0; q < xq.size(); ++q) {
    const double t = std::clamp(xq(q), x(0), x(n - 1));
    // Interval [x_j, x_{j+1}] holding t (queries are usually increasing: search from j).
    if (t < x(j))
      j = std::max<Eigen::Index>(0, std::upper_bound(x.data(), x.data() + n, t) - x.data() - 1);
    while (j + 2 < n && x(j + 1) <= t) ++j;
    if (x(j + 1) < t) j = std::upper_bound(x.data(), x.data() + n, t) - x.data() - 1;
    j = std::clamp<Eigen::Index>(j, 0, n - 2);
    const double h = x(j + 1) - x(j), a = (x(j + 1) - t) / h, b = (t - x(j)) / h;
    for (Eigen::Index c = 0; c < y.cols(); ++c) {
      if (interp == Interp::linear) {
        // numpy.interp: slope * (x - xp[j]) + fp[j]
        const double slope = (y(j + 1, c) - y(j, c)) / h;
        out(q, c) = t == x(j + 1) ? y(j + 1, c) : slope * (t - x(j)) + y(j, c);
      } else {
        const double mj = m[c](j), mk = m[c](j + 1);
        out(q, c) = a * y(j, c) + b * y(j + 1, c) +
                    ((a * a * a - a) * mj + (b * b * b - b) * mk) * h * h / 6.0;
      }
    }
  }
  return out;
}

SpaceSignal to_space(Eigen::Ref<const Eigen::VectorXd> position,
                     Eigen::Ref<const Eigen::MatrixXd> values, const ToSpaceOptions& o) {
  if (!(o.spacing > 0)) throw UsageError("--spacing must be positive");
  const Eigen::Index n = position.size();
  if (n < 2) throw DataError("--to-space needs at least two samples");
  // Glitches first: one wild sample must not decide the direction or the grid.
  SpeedGlitches g(o.rate, o.max_speed, o.spacing);
  std::vector<char> bad(static_cast<std::size_t>(n), 0);
  auto decided = [&](Eigen::Index i, double, bool glitch) {
    bad[static_cast<std::size_t>(i)] = glitch;
  };
  for (Eigen::Index i = 0; i < n; ++i) g.push(position(i), decided);
  g.finish(decided);
  if (g.count() && !o.bridge) throw DataError(g.describe() + "; --bridge skips them");
  Eigen::Index first = 0, last = n - 1;
  while (first < n && bad[static_cast<std::size_t>(first)]) ++first;
  while (last > first && bad[static_cast<std::size_t>(last)]) --last;
  if (last <= first) throw DataError("fewer than two samples without a position glitch");
  // The whole signal is here, so the direction of travel is that from the first to the last
  // good sample (a stream takes the first move's), and the samples go to the mapper in the
  // order of increasing position: a decreasing journey backwards, so that of a stop the last
  // sample in time stays and a step back is judged against the samples after it.
  const double dir = position(last) - position(first);
  if (dir == 0) throw DataError("the position channel does not move (first and last equal)");
  std::vector<Eigen::Index> order;
  order.reserve(static_cast<std::size_t>(n));
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Index i = dir < 0 ? n - 1 - k : k;
    if (!bad[static_cast<std::size_t>(i)]) order.push_back(i);
  }
  const auto m_n = static_cast<Eigen::Index>(order.size());
  Eigen::VectorXd p(m_n);
  Eigen::MatrixXd v(m_n, values.cols());
  for (Eigen::Index k = 0; k < m_n; ++k) p(k) = position(order[k]), v.row(k) = values.row(order[k]);
  ToSpaceOptions mo = o;
  mo.rate = 0;  // checked above
  SpaceMapper m(mo, static_cast<int>(values.cols()), 1);
  m.push(p, v, 0, order.data());
  m.finish(0);
  m.refuse_grid_above(kMaxGridValues);  // before the grid is allocated
  SpaceSignal s;
  s.values.resize(m.points(), values.cols());
  Eigen::Index at = 0;
  for (Eigen::MatrixXd b = m.drain(); b.rows(); b = m.drain())
    s.values.middleRows(at, b.rows()) = b, at += b.rows();
  s.start = m.start();
  s.kept = m.kept();
  s.glitches = g.count();
  s.glitch_text = g.describe();
  return s;
}

Eigen::MatrixXd to_time(double start, double rate, Eigen::Ref<const Eigen::MatrixXd> values,
                        Eigen::Ref<const Eigen::VectorXd> positions, Interp interp,
                        std::optional<double> fill) {
  const Eigen::Index n = values.rows();
  if (n < 2) throw DataError("the space-domain stream needs at least two samples");
  Eigen::VectorXd x(n);
  for (Eigen::Index i = 0; i < n; ++i) x(i) = start + static_cast<double>(i) / rate;
  const double lo = x(0), hi = x(n - 1), tol = 1e-9 / rate;
  std::vector<Eigen::Index> inside;
  for (Eigen::Index i = 0; i < positions.size(); ++i) {
    const double p = positions(i);
    if (p >= lo - tol && p <= hi + tol)
      inside.push_back(i);
    else if (!fill)
      throw DataError("position " + format_number(p) + " m of frame " + std::to_string(i) +
                      " is outside the space-domain stream [" + format_number(lo) + ", " +
                      format_number(hi) + "] m (use --fill VALUE)");
  }
  Eigen::VectorXd q(inside.size());
  for (std::size_t k = 0; k < inside.size(); ++k) q(k) = positions(inside[k]);
  Eigen::MatrixXd v = interpolate(x, values, q, interp);
  Eigen::MatrixXd out =
      Eigen::MatrixXd::Constant(positions.size(), values.cols(), fill.value_or(0));
  for (std::size_t k = 0; k < inside.size(); ++k) out.row(inside[k]) = v.row(k);
  return out;
}

}  // namespace rtw::dsp
