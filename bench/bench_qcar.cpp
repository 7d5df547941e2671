// Seconds of simulated journey per second of wall time for rtw-qcar's simulate, invert and fit
// (counter "journey_x": the real-time factor), at the two rates of the paper.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "rtw/qcar/qcar.hpp"

namespace {

namespace q = rtw::qcar;

// A red random profile (rail-like): 200 sines from 1 to 1000 Hz, amplitude 0.1 mm (10 Hz/f)^2.5.
Eigen::VectorXd profile(double rate, double seconds) {
  const Eigen::Index n = static_cast<Eigen::Index>(rate * seconds);
  std::mt19937 gen(1);
  std::uniform_real_distribution<double> phase(0, 2 * M_PI);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < 200; ++j) {
    const double f = std::pow(1000.0, j / 199.0), a = 1e-4 * std::pow(10 / f, 2.5);
    const double ph = phase(gen);
    if (f >= rate / 2) continue;
    for (Eigen::Index i = 0; i < n; ++i) u[i] += a * std::sin(2 * M_PI * f * i / rate + ph);
  }
  return u;
}

void report(benchmark::State& state, double seconds) {
  state.counters["journey_x"] = benchmark::Counter(
      seconds * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void Simulate(benchmark::State& state, q::Method method) {
  const double rate = static_cast<double>(state.range(0)), seconds = 2;
  Eigen::VectorXd u = profile(rate, seconds);
  q::IntegratorOptions o;
  o.method = method;
  for (auto _ : state) benchmark::DoNotOptimize(q::simulate(q::example(), u, rate, o).aba.data());
  report(state, seconds);
}

void Invert(benchmark::State& state, q::Method method) {
  const double rate = static_cast<double>(state.range(0)), seconds = 2;
  q::IntegratorOptions ex;
  ex.method = q::Method::exact;
  Eigen::VectorXd y = q::simulate(q::example(), profile(rate, seconds), rate, ex).aba;
  q::InvertOptions o;
  o.integrator.method = method;
  for (auto _ : state) benchmark::DoNotOptimize(q::invert(q::example(), y, rate, o).data());
  report(state, seconds);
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
  report(state, seconds);
}

BENCHMARK_CAPTURE(Simulate, cvode, q::Method::cvode)
    ->Arg(2667)
    ->Arg(20625)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(Simulate, exact, q::Method::exact)
    ->Arg(2667)
    ->Arg(20625)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(Invert, cvode, q::Method::cvode)
    ->Arg(2667)
    ->Arg(20625)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(Invert, exact, q::Method::exact)
    ->Arg(2667)
    ->Arg(20625)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(Fit)->Arg(2667)->Arg(20625)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
