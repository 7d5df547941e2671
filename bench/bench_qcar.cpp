// Seconds of simulated journey per second of wall time for rtw-qcar's simulate, invert and fit
// (counter "journey_x": the real-time factor), at the two rates of the paper, per model (the LTI
// quarter car and its three nonlinear options: Hertz contact, friction, cubic spring) and per
// integrator. CVODE's runs also report "steps_per_sample" (CVODE's internal steps per output
// sample) and "rel_err": the relative RMS difference of the output from the reference solution
// of the same problem (the same interpolant of the input, rtol 1e-12, atol 1e-16 m). The rates
// are per second of CPU time (single-threaded code on a shared machine).
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <random>
#include <tuple>

#include "../src/qcar/cvode.hpp"
#include "rtw/qcar/qcar.hpp"

namespace {

namespace q = rtw::qcar;

// A red random profile (rail-like): 200 sines from 1 to 1000 Hz, amplitude 1 um (10 Hz/f)^2.5:
// 0.5 mm RMS and an ABA of 0.3 m/s^2 RMS, the order of rtw-synth's journeys (0.65-1 m/s^2 at
// 25 km/h). (At 0.1 mm (10 Hz/f)^2.5 the ABA was 118 m/s^2 RMS and the Hertz wheel left the rail
// on every other bump.)
Eigen::VectorXd profile(double rate, double seconds) {
  const Eigen::Index n = static_cast<Eigen::Index>(rate * seconds);
  std::mt19937 gen(1);
  std::uniform_real_distribution<double> phase(0, 2 * M_PI);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < 200; ++j) {
    const double f = std::pow(1000.0, j / 199.0), a = 1e-6 * std::pow(10 / f, 2.5);
    const double ph = phase(gen);
    if (f >= rate / 2) continue;
    for (Eigen::Index i = 0; i < n; ++i) u[i] += a * std::sin(2 * M_PI * f * i / rate + ph);
  }
  return u;
}

enum Model { linear, hertz, friction, cubic, all };
const char* const kModelNames[] = {"linear", "hertz", "friction", "cubic", "all"};

// The example wheel with one nonlinear option at the strength of the unit tests.
q::QuarterCarParams model(int m) {
  q::QuarterCarParams p = q::example();
  if (m == hertz || m == all) p.c_h = 1e11;  // tangent stiffness 8.6e7 N/m at the static load
  if (m == friction || m == all) p.f_c = 200;
  if (m == cubic || m == all) p.k_3 = 1e12;
  return p;
}

void report(benchmark::State& state, double seconds) {
  state.counters["journey_x"] = benchmark::Counter(
      seconds * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

double rel_rms(const Eigen::VectorXd& a, const Eigen::VectorXd& ref) {
  return std::sqrt((a - ref).squaredNorm() / ref.squaredNorm());
}

constexpr double kSeconds = 2;

q::IntegratorOptions reference_options(q::Interpolant i) {
  q::IntegratorOptions o;
  o.interpolant = i;
  o.rtol = 1e-12;
  o.atol = 1e-16;
  return o;
}

// The same problem solved tightly, cached per (model, rate, interpolant, simulate/invert).
const Eigen::VectorXd& reference(int m, double rate, q::Interpolant i, bool invert,
                                 const Eigen::VectorXd& input) {
  static std::map<std::tuple<int, double, int, bool>, Eigen::VectorXd> cache;
  auto key = std::make_tuple(m, rate, static_cast<int>(i), invert);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  q::InvertOptions io;
  io.integrator = reference_options(i);
  Eigen::VectorXd r = invert ? q::invert(model(m), input, rate, io)
                             : q::simulate(model(m), input, rate, io.integrator).aba;
  return cache.emplace(key, std::move(r)).first->second;
}

// Runs the integrator directly, for its step count.
long cvode_steps(int m, const Eigen::VectorXd& u, double rate, const q::IntegratorOptions& o) {
  const q::QuarterCarParams p = model(m);
  const double d0 = p.hertz_compression();
  q::detail::OdeProblem problem;
  problem.rhs = [&p, d0](double w, const Eigen::Vector4d& x, Eigen::Vector4d& dx) {
    q::detail::Forces f = q::detail::forces(p, d0, w, x);
    dx << -f.suspension / p.m_s, (f.suspension + f.contact) / p.m_us, x[0], x[1];
  };
  problem.scale = q::detail::state_scale(p);
  problem.rest = Eigen::Vector4d(0, 0, 1, 1);
  q::detail::OdeStream s(problem, rate, o);
  struct : q::detail::Sink {
    void begin(Eigen::Index) override {}
    void take(const q::detail::States&) override {}
  } none;
  s.push(u, none);
  s.finish(none);
  return s.steps();
}

// args: rate, model, interpolant (0 cubic, 1 linear), multistep (0 bdf, 1 adams), solver (0
// dense, 1 band, 2 fixed point), -log10 rtol
q::IntegratorOptions cvode_options(const benchmark::State& state) {
  q::IntegratorOptions o;
  o.interpolant = state.range(2) ? q::Interpolant::linear : q::Interpolant::cubic;
  o.multistep = state.range(3) ? q::Multistep::adams : q::Multistep::bdf;
  o.solver = state.range(4) == 0   ? q::LinearSolver::dense
             : state.range(4) == 1 ? q::LinearSolver::band
                                   : q::LinearSolver::fixed_point;
  if (state.range(5) > 0) o.rtol = std::pow(10.0, -static_cast<double>(state.range(5)));
  return o;
}

void Simulate(benchmark::State& state) {
  const double rate = static_cast<double>(state.range(0));
  const int m = static_cast<int>(state.range(1));
  const Eigen::VectorXd u = profile(rate, kSeconds);
  const q::IntegratorOptions o = cvode_options(state);
  Eigen::VectorXd y;
  for (auto _ : state) {
    y = q::simulate(model(m), u, rate, o).aba;
    benchmark::DoNotOptimize(y.data());
  }
  report(state, kSeconds);
  state.SetLabel(kModelNames[m]);
  state.counters["steps_per_sample"] =
      static_cast<double>(cvode_steps(m, u, rate, o)) / static_cast<double>(u.size());
  state.counters["rel_err"] = rel_rms(y, reference(m, rate, o.interpolant, false, u));
}

void Invert(benchmark::State& state) {
  const double rate = static_cast<double>(state.range(0));
  const int m = static_cast<int>(state.range(1));
  q::IntegratorOptions ex;
  ex.method = m == linear ? q::Method::exact : q::Method::cvode;
  const Eigen::VectorXd y =
      q::simulate(model(m), profile(rate, kSeconds), rate, reference_options(q::Interpolant::cubic))
          .aba;
  q::InvertOptions o;
  o.integrator = cvode_options(state);
  Eigen::VectorXd u;
  for (auto _ : state) {
    u = q::invert(model(m), y, rate, o);
    benchmark::DoNotOptimize(u.data());
  }
  report(state, kSeconds);
  state.SetLabel(kModelNames[m]);
  state.counters["rel_err"] = rel_rms(u, reference(m, rate, o.integrator.interpolant, true, y));
}

void SimulateExact(benchmark::State& state) {
  const double rate = static_cast<double>(state.range(0));
  Eigen::VectorXd u = profile(rate, kSeconds);
  q::IntegratorOptions o;
  o.method = q::Method::exact;
  for (auto _ : state) benchmark::DoNotOptimize(q::simulate(q::example(), u, rate, o).aba.data());
  report(state, kSeconds);
}

void InvertExact(benchmark::State& state) {
  const double rate = static_cast<double>(state.range(0));
  q::IntegratorOptions ex;
  ex.method = q::Method::exact;
  Eigen::VectorXd y = q::simulate(q::example(), profile(rate, kSeconds), rate, ex).aba;
  q::InvertOptions o;
  o.integrator.method = q::Method::exact;
  for (auto _ : state) benchmark::DoNotOptimize(q::invert(q::example(), y, rate, o).data());
  report(state, kSeconds);
}

void Fit(benchmark::State& state) {
  const double rate = static_cast<double>(state.range(0)), seconds = 5;
  Eigen::VectorXd u = profile(rate, seconds);
  q::IntegratorOptions ex;
  ex.method = q::Method::exact;
  Eigen::VectorXd y = q::simulate(q::example(), u, rate, ex).aba;
  q::QuarterCarParams start = q::example();
  start.m_s *= 3, start.k_s /= 3, start.c *= 3, start.k_us /= 3;
  for (auto _ : state) benchmark::DoNotOptimize(q::fit(u, y, rate, start).rmse);
  report(state, kSeconds);
}

// The default CVODE settings (cubic interpolant, Adams, fixed point, default tolerances) on every
// model at both rates, then the alternatives on the LTI and the combined model at 20 625 Hz.
void defaults(benchmark::internal::Benchmark* b) {
  b->ArgNames({"rate", "model", "linear_input", "adams", "solver", "rtol"});
  for (int rate : {2667, 20625})
    for (int m = linear; m <= all; ++m) b->Args({rate, m, 0, 1, 2, 0});
}
void alternatives(benchmark::internal::Benchmark* b) {
  b->ArgNames({"rate", "model", "linear_input", "adams", "solver", "rtol"});
  for (int m : {int{linear}, int{all}}) {
    for (int adams : {0, 1})
      for (int solver : {0, 1, 2}) b->Args({20625, m, 0, adams, solver, 0});
    for (int rtol : {5, 7, 8}) b->Args({20625, m, 0, 1, 2, rtol});
    b->Args({20625, m, 1, 0, 0, 10});  // the old way: linear input, a stop at every sample
  }
}

BENCHMARK(Simulate)->Apply(defaults)->Unit(benchmark::kMillisecond);
BENCHMARK(Invert)->Apply(defaults)->Unit(benchmark::kMillisecond);
BENCHMARK(Simulate)->Name("SimulateAlt")->Apply(alternatives)->Unit(benchmark::kMillisecond);
BENCHMARK(SimulateExact)->Arg(2667)->Arg(20625)->Unit(benchmark::kMillisecond);
BENCHMARK(InvertExact)->Arg(2667)->Arg(20625)->Unit(benchmark::kMillisecond);
BENCHMARK(Fit)->Arg(2667)->Arg(20625)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
