// The Kalman filter and the blocked state smoother of the quarter car (the Rauch-Tung-Striebel
// smoother in Durbin and Koopman's form; rtw/qcar/smoother.hpp).
#include "rtw/qcar/smoother.hpp"

#include <Eigen/LU>
#include <cmath>
#include <map>
#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "rtw/error.hpp"

namespace rtw::qcar {

namespace {

constexpr double kPi = std::numbers::pi;

// The rows of the augmented system, built state by state.
class Builder {
 public:
  explicit Builder(int n) : A(Eigen::MatrixXd::Zero(n, n)) {}
  Eigen::RowVectorXd unit(int i) const {
    Eigen::RowVectorXd e = Eigen::RowVectorXd::Zero(A.cols());
    e[i] = 1;
    return e;
  }
  // A 2nd-order Butterworth high-pass at w0 (rad/s) on input row r: states a, b with a' = b,
  // b' = r - w0^2 a - sqrt2 w0 b; its output s^2 / (s^2 + sqrt2 w0 s + w0^2) r.
  Eigen::RowVectorXd highpass2(const Eigen::RowVectorXd& r, int a, int b, double w0) {
    const Eigen::RowVectorXd out = r - w0 * w0 * unit(a) - std::sqrt(2.0) * w0 * unit(b);
    A.row(a) = unit(b);
    A.row(b) = out;
    return out;
  }
  // A first-order high-pass s / (s + w) on input row r: state z' = r - w z, the output z'.
  Eigen::RowVectorXd highpass1(const Eigen::RowVectorXd& r, int z, double w) {
    const Eigen::RowVectorXd out = r - w * unit(z);
    A.row(z) = out;
    return out;
  }
  Eigen::MatrixXd A;
};

struct Layout {
  int german = 0, rough = -1, band = -1, car = 0, sensor = 0, support = -1, n = 0;
};

Layout layout(const SmootherModel& m) {
  Layout l;
  int n = 2;
  if (m.prior.a_r > 0) l.rough = n++;
  if (m.prior.band_low > 0) l.band = n, n += 4;
  l.car = n, n += 4;
  l.sensor = n, n += static_cast<int>(m.sensor.highpass.size());
  if (m.support.level > 0) l.support = n, n += 2 * m.support.harmonics;
  l.n = n;
  return l;
}

}  // namespace

AugmentedSystem augmented_system(const SmootherModel& m, double v) {
  const Layout l = layout(m);
  const ProfilePrior& p = m.prior;
  Builder b(l.n);
  AugmentedSystem s;
  const int harmonics = l.support >= 0 ? m.support.harmonics : 0;
  s.L = Eigen::MatrixXd::Zero(l.n, (l.rough >= 0 ? 2 : 1) + harmonics);
  s.intensity = Eigen::VectorXd::Zero(s.L.cols());
  // The German spectrum's shaping filter w_c / ((p + w_r)(p + w_c)) in space, driven by white
  // noise of two-sided intensity pi a_v (one-sided S(W) = |G|^2 pi a_v / pi); in time every pole
  // scales by v and the intensity by v.
  b.A(0, 0) = -v * p.w_r;
  b.A(1, 1) = -v * p.w_c;
  b.A(1, 0) = v * p.w_c;
  s.L(0, 0) = 1;
  s.intensity[0] = v * kPi * p.a_v;
  Eigen::RowVectorXd u = b.unit(1);
  if (l.rough >= 0) {  // 1 / (p + w_b), intensity pi a_r
    b.A(l.rough, l.rough) = -v * p.w_b;
    s.L(l.rough, 1) = 1;
    s.intensity[1] = v * kPi * p.a_r;
    u += b.unit(l.rough);
  }
  if (l.band >= 0) {  // the zero-phase band's |HP|^4 as two causal sections (the same power)
    const double w0 = 2 * kPi * p.band_low;
    u = b.highpass2(u, l.band, l.band + 1, w0);
    u = b.highpass2(u, l.band + 2, l.band + 3, w0);
  }
  // The quarter car driven by the profile (eqs. 2-6); its ABA y = C x + D u.
  const StateSpace car = state_space(m.vehicle);
  Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(4, l.n);
  rows.middleCols(l.car, 4) = car.A;
  for (int i = 0; i < 4; ++i) b.A.row(l.car + i) = rows.row(i) + car.B[i] * u;
  Eigen::RowVectorXd y = b.A.row(l.car + 1);  // x_us''
  for (std::size_t k = 0; k < m.sensor.highpass.size(); ++k)
    y = b.highpass1(y, l.sensor + static_cast<int>(k), 2 * kPi * m.sensor.highpass[k]);
  // The quarter car's states relative to what they follow (x_s' - x_us', x_us' - u',
  // x_s - x_us, x_us - u): at low frequencies the wheel and the frame ride on the profile, and
  // in absolute coordinates the covariance of the three is nearly singular.
  Eigen::MatrixXd T = Eigen::MatrixXd::Identity(l.n, l.n);
  T.row(l.car) -= b.unit(l.car + 1);
  T.row(l.car + 1) -= u * b.A;
  T.row(l.car + 2) -= b.unit(l.car + 3);
  T.row(l.car + 3) -= u;
  y *= m.sensor.gain;
  // The support's resonators a'' + 2 zeta w a' + w^2 a = noise, the ABA their rate a' (rms
  // `level` with intensity 4 zeta w level^2), after the sensor: their level is as recorded.
  for (int h = 0; h < harmonics; ++h) {
    const int a = l.support + 2 * h, c = static_cast<int>(s.L.cols()) - harmonics + h;
    const double w = 2 * kPi * v * (h + 1) / m.support.spacing, z = m.support.damping;
    b.A(a, a + 1) = 1;
    b.A(a + 1, a) = -w * w;
    b.A(a + 1, a + 1) = -2 * z * w;
    s.L(a + 1, c) = 1;
    s.intensity[c] = 4 * z * w * m.support.level * m.support.level;
    y += b.unit(a + 1);
  }
  const Eigen::MatrixXd Ti = T.inverse();
  s.A = T * b.A * Ti;
  s.L = T * s.L;
  s.H = y * Ti;
  s.profile = u * Ti;
  return s;
}

namespace {

// x[k+1] = Phi x[k] + w[k], cov w = Q (Van Loan), in the scaled coordinates of the smoother.
struct Transition {
  Eigen::MatrixXd Phi, Q;
};

Transition discretise(const AugmentedSystem& s, double T, const Eigen::VectorXd& scale) {
  const Eigen::Index n = s.A.rows();
  const Eigen::MatrixXd Si = scale.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd A = Si * s.A * scale.asDiagonal();
  const Eigen::MatrixXd L = Si * s.L;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  M.topLeftCorner(n, n) = -A * T;
  M.topRightCorner(n, n) = L * s.intensity.asDiagonal() * L.transpose() * T;
  M.bottomRightCorner(n, n) = A.transpose() * T;
  const Eigen::MatrixXd E = M.exp();
  Transition t;
  t.Phi = E.bottomRightCorner(n, n).transpose();
  t.Q = t.Phi * E.topRightCorner(n, n);
  t.Q = 0.5 * (t.Q + t.Q.transpose()).eval();
  return t;
}

// The stationary covariance of x[k+1] = Phi x[k] + w, by doubling: P = sum_k Phi^k Q Phi'^k.
Eigen::MatrixXd stationary(Eigen::MatrixXd Phi, Eigen::MatrixXd Q) {
  Eigen::MatrixXd P = Q;
  for (int i = 0; i < 64; ++i) {
    const Eigen::MatrixXd next = P + Phi * P * Phi.transpose();
    Phi = (Phi * Phi).eval();
    const double change = (next - P).norm();
    P = next;
    if (change <= 1e-15 * P.norm()) break;
  }
  return 0.5 * (P + P.transpose());
}

// The smoother is the state smoother of Durbin and Koopman (Time Series Analysis by State Space
// Methods, sec. 4.4), the RTS smoother rewritten with a backward adjoint r: with the predicted
// state a_k, covariance P_k, innovation v_k = y_k - H a_k of variance F_k, filter gain
// k_k = P_k H' / F_k and L_k = Phi_k (I - k_k H),
//   r_{k-1} = H' v_k / F_k + L_k' r_k,        N_{k-1} = H' H / F_k + L_k' N_k L_k,
//   profile_k = u (a_k + P_k r_{k-1}),       var_k = u P_k u' - (P_k u')' N_{k-1} (P_k u'),
// from r = 0, N = 0 after the newest sample. Unlike the RTS gain P_f Phi' P^-1 it inverts no
// covariance: the predicted covariance of the quarter car is nearly singular (condition 1e18 in
// SI units: the wheel follows the profile to nanometres).

// The steady state of one transition: P of the filter's Riccati equation
// P = Phi P (I + G P)^-1 Phi' + Q, G = H' H / R, by the structure-preserving doubling algorithm
// (Chu, Fan and Lin 2005; quadratic convergence), and N of N = H' H / F + L' N L by doubling.
struct Steady {
  const Transition* t = nullptr;
  Eigen::MatrixXd P, L, N;  // N: the smoother's steady N_{k-1}
  Eigen::VectorXd k;        // the filter gain P H' / F
  Eigen::VectorXd Pu;       // P u'
  double F = 0, sd = 0;     // innovation variance, the profile's posterior SD
};

Eigen::MatrixXd riccati(const Transition& t, const Eigen::RowVectorXd& H, double R) {
  const Eigen::Index n = t.Phi.rows();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd A = t.Phi.transpose(), G = H.transpose() * H / R, P = t.Q;
  for (int i = 0; i < 80; ++i) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> W(I + G * P);
    const Eigen::MatrixXd WA = W.solve(A);
    const Eigen::MatrixXd next = P + A.transpose() * P * WA;
    G = (G + A * W.solve(G * A.transpose())).eval();
    A = (A * WA).eval();
    const double change = (next - P).norm();
    P = 0.5 * (next + next.transpose());
    if (change <= 1e-14 * P.norm()) break;
  }
  return P;
}

Steady steady_state(const Transition& t, const Eigen::RowVectorXd& H, double R,
                    const Eigen::RowVectorXd& profile) {
  Steady s;
  s.t = &t;
  s.P = riccati(t, H, R);
  const Eigen::VectorXd PH = s.P * H.transpose();
  s.F = H.dot(PH) + R;
  s.k = PH / s.F;
  s.L = t.Phi - t.Phi * s.k * H;
  Eigen::MatrixXd N = H.transpose() * H / s.F, Lk = s.L;
  for (int i = 0; i < 80; ++i) {
    const Eigen::MatrixXd step = Lk.transpose() * N * Lk;
    N += step;
    Lk = (Lk * Lk).eval();
    if (step.norm() <= 1e-15 * N.norm()) break;
  }
  s.Pu = s.P * profile.transpose();
  s.sd = std::sqrt(std::max(0.0, profile.dot(s.Pu) - s.Pu.dot(N * s.Pu)));
  s.N = std::move(N);
  return s;
}

}  // namespace

struct KalmanSmoother::Impl {
  SmootherModel model;
  double rate;
  SmootherOptions opt;
  Eigen::Index n = 0, lag = 0, block = 0, cap = 0;
  Eigen::VectorXd scale;          // state i = scale[i] * scaled state i
  Eigen::RowVectorXd H, profile;  // in scaled coordinates
  double R = 0;                   // measurement noise variance per sample
  std::map<long, Transition> transitions;
  std::map<long, Steady> steadies;
  // The ring buffer of the samples not yet emitted: the predicted state a_k, the innovation
  // v_k and 1 / F_k (0 for a missing sample), the transition from k to k + 1 and either P_k
  // (while the filter settles, and always with SmootherOptions::exact) or the steady state of
  // that transition.
  Eigen::MatrixXd a;  // n x cap
  std::vector<Eigen::MatrixXd> Pk;
  Eigen::VectorXd innovation, Finv;
  std::vector<const Transition*> next;
  std::vector<const Steady*> steady_at;
  Eigen::Index first = 0, count = 0;  // ring positions
  Eigen::VectorXd x;                  // the newest prediction (scaled)
  Eigen::VectorXd work;               // a state-sized product, allocated once
  Eigen::MatrixXd P;
  bool started = false, settling = true;
  double loglik = 0;

  Impl(const SmootherModel& m, double r, const SmootherOptions& o) : model(m), rate(r), opt(o) {
    if (!(rate > 0)) throw DataError("smoother: the rate must be positive");
    lag = std::max<Eigen::Index>(1, std::llround(o.lag * rate));
    block = std::max<Eigen::Index>(1, std::llround(o.block * rate));
    cap = lag + block + 1;
    R = model.noise_density * rate / 2;
  }

  // The speed bins: relative steps of speed_step from 1 m/s up, steps of 0.1 m/s below it (a
  // train starting or stopping passes hundreds of relative steps below 1 m/s, where no estimate
  // is valid; 0 is a standing train, the prior frozen in time). Keys below 0 are the low ones.
  static constexpr double kLowStep = 0.1;  // m/s
  long key_of(double v) const {
    if (v < 1) return -1 - std::lround(v / kLowStep);
    return std::lround(std::log(v) / std::log1p(opt.speed_step));
  }
  double speed_of(long key) const {
    if (key < 0) return static_cast<double>(-1 - key) * kLowStep;
    return std::exp(static_cast<double>(key) * std::log1p(opt.speed_step));
  }

  const Transition& transition(double v) {
    v = std::max(v, 0.0);
    const long key = key_of(v);
    auto it = transitions.find(key);
    if (it != transitions.end()) return it->second;
    const double vq = speed_of(key);
    return transitions.emplace(key, discretise(augmented_system(model, vq), 1 / rate, scale))
        .first->second;
  }

  const Steady& steady(double v) {
    const long key = key_of(std::max(v, 0.0));
    auto it = steadies.find(key);
    if (it != steadies.end()) return it->second;
    return steadies.emplace(key, steady_state(transition(v), H, R, profile)).first->second;
  }

  void start(double v) {
    // Scale every state by its stationary SD at the first speed (at least 1 m/s), so that the
    // covariances are of order one whatever the states' units.
    const AugmentedSystem s = augmented_system(model, std::max(v, 1.0));
    n = s.A.rows();
    scale = Eigen::VectorXd::Ones(n);
    const Transition t = discretise(s, 1 / rate, scale);
    const Eigen::MatrixXd P0 = stationary(t.Phi, t.Q);
    for (Eigen::Index i = 0; i < n; ++i) scale[i] = std::sqrt(std::max(P0(i, i), 1e-300));
    H = s.H * scale.asDiagonal();
    profile = s.profile * scale.asDiagonal();
    x = Eigen::VectorXd::Zero(n);
    work.resize(n);
    a.resize(n, cap), innovation.resize(cap), Finv.resize(cap);
    next.assign(static_cast<std::size_t>(cap), nullptr);
    steady_at.assign(static_cast<std::size_t>(cap), nullptr);
    Pk.assign(static_cast<std::size_t>(cap), Eigen::MatrixXd());
    const Transition& t0 = transition(v);
    P = stationary(t0.Phi, t0.Q);
    started = true;
  }

  Eigen::Index slot(Eigen::Index k) const { return (first + k) % cap; }

  // Filters one sample: its prediction and innovation stored, then the next prediction.
  void filter(double y, double speed) {
    if (!started) start(speed);
    const Eigen::Index s = slot(count);
    const auto i = static_cast<std::size_t>(s);
    a.col(s) = x;
    // From the record's start the covariance is recursed until the filter's gain is the steady
    // one of the current speed to 0.1 %: a filter started in its steady state would take many of
    // its slowest time constants (seconds) to forget the unknown initial state.
    const Steady* st = nullptr;
    if (!opt.exact) {
      st = &steady(speed);
      if (settling) {
        const Eigen::VectorXd g = P * H.transpose() / (H.dot(P * H.transpose()) + R);
        settling = (g - st->k).norm() > 1e-3 * st->k.norm();
      }
      if (settling) st = nullptr;
    }
    const Transition& t = st ? *st->t : transition(speed);
    next[i] = &t;
    steady_at[i] = st;
    double F = 0;
    Eigen::VectorXd PH;
    if (st) {
      F = st->F;
      Pk[i].resize(0, 0);
    } else {
      Pk[i] = P;
      PH = P * H.transpose();
      F = H.dot(PH) + R;
    }
    const bool seen = std::isfinite(y);
    const double e = seen ? y - H.dot(x) : 0;
    innovation[s] = e;
    Finv[s] = seen ? 1 / F : 0;
    if (seen) {
      loglik -= 0.5 * (std::log(2 * kPi * F) + e * e / F);
      x += (st ? st->k : Eigen::VectorXd(PH / F)) * e;
      if (!st) P -= PH * PH.transpose() / F;
    }
    ++count;
    work.noalias() = t.Phi * x;
    x.swap(work);
    if (!st) P = (t.Phi * P * t.Phi.transpose() + t.Q).eval(), P = 0.5 * (P + P.transpose());
  }

  // The backward pass from the newest sample over the whole buffer; the oldest `emit` out.
  Eigen::MatrixXd backward(Eigen::Index emit) {
    Eigen::MatrixXd out(emit, 2);
    Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
    Eigen::MatrixXd N = Eigen::MatrixXd::Zero(n, n);
    const Eigen::MatrixXd* steady_N = nullptr;  // N is this steady one (not copied per sample)
    for (Eigen::Index k = count - 1; k >= 0; --k) {
      const Eigen::Index s = slot(k);
      const auto i = static_cast<std::size_t>(s);
      if (const Steady* st = steady_at[i]) {
        // r_{k-1} = H' v / F + L' r (L the steady one; 1 / F is 0 for a missing sample).
        work.noalias() = (Finv[s] > 0 ? st->L : st->t->Phi).transpose() * r;
        work += H.transpose() * (innovation[s] * Finv[s]);
        r.swap(work);
        if (k < emit) out(k, 0) = profile.dot(a.col(s)) + st->Pu.dot(r), out(k, 1) = st->sd;
        steady_N = &st->N;  // for a settling sample before it
        continue;
      }
      if (steady_N) N = *steady_N, steady_N = nullptr;
      const Eigen::MatrixXd& Pm = Pk[i];
      const Eigen::MatrixXd& Phi = next[i]->Phi;
      const Eigen::VectorXd g = Pm * H.transpose() * Finv[s];  // the filter gain (0: missing)
      // L' r = (I - g H)' Phi' r and L' N L = (I - g H)' (Phi' N Phi) (I - g H).
      const Eigen::VectorXd w = Phi.transpose() * r;
      r = w - H.transpose() * g.dot(w) + H.transpose() * (innovation[s] * Finv[s]);
      const Eigen::MatrixXd M = Phi.transpose() * N * Phi;
      const Eigen::VectorXd Mg = M * g;
      N = M - H.transpose() * Mg.transpose() - Mg * H + (g.dot(Mg) + Finv[s]) * H.transpose() * H;
      if (k < emit) {
        const Eigen::VectorXd Pu = Pm * profile.transpose();
        out(k, 0) = profile.dot(a.col(s) + Pm * r);
        out(k, 1) = std::sqrt(std::max(0.0, profile.dot(Pu) - Pu.dot(N * Pu)));
      }
    }
    first = slot(emit);
    count -= emit;
    return out;
  }
};

KalmanSmoother::KalmanSmoother(const SmootherModel& m, double rate, const SmootherOptions& o)
    : impl_(std::make_unique<Impl>(m, rate, o)) {}
KalmanSmoother::~KalmanSmoother() = default;
KalmanSmoother::KalmanSmoother(KalmanSmoother&&) noexcept = default;
KalmanSmoother& KalmanSmoother::operator=(KalmanSmoother&&) noexcept = default;

Eigen::MatrixXd KalmanSmoother::push(const Eigen::Ref<const Eigen::VectorXd>& aba,
                                     const Eigen::Ref<const Eigen::VectorXd>& speed) {
  Impl& m = *impl_;
  std::vector<Eigen::MatrixXd> parts;
  Eigen::Index rows = 0;
  for (Eigen::Index i = 0; i < aba.size(); ++i) {
    m.filter(aba[i], speed[i]);
    if (m.count == m.cap) parts.push_back(m.backward(m.block)), rows += m.block;
  }
  Eigen::MatrixXd out(rows, 2);
  for (Eigen::Index at = 0; const auto& p : parts) out.middleRows(at, p.rows()) = p, at += p.rows();
  return out;
}

Eigen::MatrixXd KalmanSmoother::finish() {
  Impl& m = *impl_;
  if (m.count == 0) return Eigen::MatrixXd(0, 2);
  return m.backward(m.count);
}

double KalmanSmoother::log_likelihood() const {
  return impl_->loglik;
}

Smoothed smooth(const SmootherModel& m, const Eigen::VectorXd& aba, const Eigen::VectorXd& speed,
                double rate, const SmootherOptions& o) {
  KalmanSmoother k(m, rate, o);
  Eigen::MatrixXd a = k.push(aba, speed), b = k.finish();
  Smoothed s;
  s.profile.resize(aba.size());
  s.sd.resize(aba.size());
  s.profile << a.col(0), b.col(0);
  s.sd << a.col(1), b.col(1);
  s.log_likelihood = k.log_likelihood();
  return s;
}

SmootherModel scale_intensities(SmootherModel m, double alpha) {
  m.prior.a_v *= alpha;
  m.prior.a_r *= alpha;
  m.support.level *= std::sqrt(alpha);
  m.noise_density *= alpha;
  return m;
}

double moment_scale(const SmootherModel& m, const std::vector<AbaRecord>& records, double rate,
                    Eigen::Index edge, const SmootherOptions& o) {
  // V(v) on the speeds rounded to 0.1 % (V changes by less than that between them).
  std::map<long, double> variance;
  auto V = [&](double v) {
    const long key = std::lround(std::log(v) / 1e-3);
    auto [it, fresh] = variance.try_emplace(key, 0.0);
    if (fresh) it->second = prior_variance(m.prior, std::exp(static_cast<double>(key) * 1e-3));
    return it->second;
  };
  double estimate = 0, predicted = 0;
  Eigen::Index used = 0;
  for (const auto& r : records) {
    const Smoothed s = smooth(m, r.aba, r.speed, rate, o);
    for (Eigen::Index k = edge; k < r.aba.size() - edge; ++k) {
      const double v = std::abs(r.speed[k]);
      if (!(v >= 1) || !std::isfinite(s.profile[k]) || !std::isfinite(s.sd[k])) continue;
      estimate += s.profile[k] * s.profile[k];
      predicted += V(v) - s.sd[k] * s.sd[k];
      ++used;
    }
  }
  if (used == 0) throw DataError("no sample at 1 m/s or more away from the records' ends");
  if (!(predicted > 0) || !(estimate > 0))
    throw DataError("the model predicts no variance for its estimate: no scale of its noise");
  return estimate / predicted;
}

}  // namespace rtw::qcar
