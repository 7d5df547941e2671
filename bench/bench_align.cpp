// rtw-align's whole chain: a 1 km reference (2 mm spacing) against a 1 km journey at 2 667 Hz.
#include <benchmark/benchmark.h>

#include <cmath>
#include <ctime>
#include <random>

#include "rtw/align/align.hpp"

namespace {

struct Case {
  rtw::Signal aba, reference;
};

Case make_case() {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> a, k, phi;
  for (int i = 0; i < 20; ++i) {
    double lambda = 0.1 * std::pow(30.0, u(rng));
    a.push_back(2e-4 * lambda), k.push_back(2 * M_PI / lambda), phi.push_back(2 * M_PI * u(rng));
  }
  auto h = [&](double x, bool second) {
    double v = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
      v += second ? -a[i] * k[i] * k[i] * std::sin(k[i] * x + phi[i])
                  : a[i] * std::sin(k[i] * x + phi[i]);
    return v;
  };
  const double rate = 2667, speed = 5, length = 1000;
  const auto n = static_cast<Eigen::Index>(length / speed * rate);
  Case c;
  c.aba.header = rtw::Header::make(2, rtw::Domain::time, rate);
  c.aba.header.set_channels({"aba_left", "position"}, {"m/s^2", "m"});
  c.aba.frames.resize(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    double x = 10 + speed * i / rate;
    c.aba.frames(i, 0) = h(x, true) * speed * speed;
    c.aba.frames(i, 1) = x + 1.7;
  }
  const auto m = static_cast<Eigen::Index>((length + 20) * 500);
  c.reference.header = rtw::Header::make(1, rtw::Domain::space, 500);
  c.reference.header.set_channels({"profile_left"}, {"m"});
  c.reference.frames.resize(m, 1);
  for (Eigen::Index i = 0; i < m; ++i) c.reference.frames(i, 0) = h(i / 500.0, false);
  return c;
}

// The paper's single shift (--rigid).
void BM_Align1km(benchmark::State& state) {
  static const Case c = make_case();
  for (auto _ : state) {
    rtw::align::AlignReport report;
    auto out = rtw::align::align(c.aba, "aba", c.reference, "ref", {.rigid = true}, report);
    benchmark::DoNotOptimize(out.frames.data());
    if (std::abs(report.shift_m - 1.7) > 1e-3) state.SkipWithError("wrong shift");
  }
  state.counters["journey_samples"] = static_cast<double>(c.aba.frames.rows());
}
BENCHMARK(BM_Align1km)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The default drift mode: the rigid shift, then about 1000 windows in three passes and the curve.
void BM_AlignDrift1km(benchmark::State& state) {
  static const Case c = make_case();
  const std::clock_t cpu0 = std::clock();  // process CPU time: both threads
  for (auto _ : state) {
    rtw::align::AlignReport report;
    auto out = rtw::align::align(c.aba, "aba", c.reference, "ref", {}, report);
    benchmark::DoNotOptimize(out.frames.data());
    if (report.mode != "drift" || report.correction_rms > 1e-3)
      state.SkipWithError("drift not resolved or a correction the data do not need");
  }
  state.counters["journey_samples"] = static_cast<double>(c.aba.frames.rows());
  state.counters["process_cpu_s"] = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC /
                                    static_cast<double>(state.iterations());
}
BENCHMARK(BM_AlignDrift1km)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
