// rtw-qcar's simulate and invert at the ABA rate of 20 625 Hz, per model (the LTI quarter car and
// its three nonlinear options, Hertz contact, friction, cubic spring, and all three together) and
// per method, on 20 s of a rail-like red profile pushed through the streaming kernels in the
// programs' blocks. Counters:
// - journey_x: seconds of journey per second of CPU time (the real-time factor; Google
//   Benchmark's rates are per CPU second: the machine is shared, and the code is single-threaded);
// - steps_per_sample: CVODE's internal steps per output sample (0 for --method exact);
// - rel_err: the relative RMS difference of the output from the reference solution of the same
//   problem (the C1 cubic interpolant of the input): for the LTI model the exact response to it
//   (matrix exponentials), for the nonlinear ones CVODE at rtol 1e-11, atol 1e-16 m (the inverse
//   with its four states in CVODE, not the default's exact wheel). For
//   --method exact (the first-order hold, another problem) it is the difference of the two
//   interpolants.
// Plus the fit of the LTI parameters (exact discretisation), and the Kalman/RTS smoother at
// 2 667 Hz on a journey's speed profile (standing, accelerating, cruising, braking).
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <tuple>

#include "../tests/unit/qcar_test_util.hpp"
#include "rtw/qcar/qcar.hpp"
#include "rtw/qcar/smoother.hpp"

namespace {

namespace q = rtw::qcar;

constexpr double kRate = 20625, kSeconds = 20;

enum Model { linear, hertz, friction, cubic, all };
const char* const kModelNames[] = {"linear", "hertz", "friction", "cubic", "all"};

// The example wheel with one nonlinear option at the strength of the unit tests.
q::QuarterCarParams model(int m) {
  q::QuarterCarParams p = q::example();
  if (m == hertz || m == all) p.c_h = 1e11;  // tangent stiffness 1.2e9 N/m at the static load
  if (m == friction || m == all) p.f_c = 200;
  if (m == cubic || m == all) p.k_3 = 1e12;
  return p;
}

// The methods: CVODE's defaults (Adams, fixed-point iteration), the exact discretisation (LTI
// only), and the alternatives of CVODE's multistep method, iteration and tolerance.
enum Variant {
  defaults,
  exact,
  bdf_dense,
  bdf_band,
  adams_dense,
  loose,
  tight_tol,
  four_states,
  max_order_4
};
const char* const kVariantNames[] = {"cvode",
                                     "exact",
                                     "cvode_bdf_dense",
                                     "cvode_bdf_band",
                                     "cvode_adams_dense",
                                     "cvode_rtol_1e-6_atol_1e-11",
                                     "cvode_rtol_1e-8_atol_1e-13",
                                     "cvode_four_states",
                                     "cvode_max_order_4"};

// inverse: from invert's default tolerances (q::inverse_integrator); the four-state inverse at
// the forward model's, its defaults before.
q::IntegratorOptions options(int v, bool inverse = false) {
  q::IntegratorOptions o =
      inverse && v != four_states ? q::inverse_integrator() : q::IntegratorOptions{};
  if (v == exact) o.method = q::Method::exact;
  if (v == bdf_dense || v == bdf_band) o.multistep = q::Multistep::bdf;
  if (v == bdf_dense || v == adams_dense) o.solver = q::LinearSolver::dense;
  if (v == bdf_band) o.solver = q::LinearSolver::band;
  if (v == loose) o.rtol = 1e-6, o.atol = 1e-11;  // the defaults before (2.5 % on the Hertz ABA)
  if (v == tight_tol) o.rtol = 1e-8, o.atol = 1e-13;
  if (v == four_states) o.exact_wheel = false;  // invert: the formulation before
  if (v == max_order_4) o.max_order = 4;
  return o;
}

q::IntegratorOptions tight() {
  q::IntegratorOptions o;
  o.rtol = 1e-11;
  o.atol = 1e-16;
  return o;
}

const Eigen::VectorXd& input() {
  static const Eigen::VectorXd u =
      q::red_profile(static_cast<Eigen::Index>(kRate * kSeconds), kRate);
  return u;
}

// The reference ABA of the model and the reference inverse of it (drift-suppressed), cached.
struct Reference {
  Eigen::VectorXd aba, profile;
};
const Reference& reference(int m) {
  static std::map<int, Reference> cache;
  auto it = cache.find(m);
  if (it != cache.end()) return it->second;
  const q::QuarterCarParams p = model(m);
  const q::InvertOptions io;  // the default drift suppression
  Reference r;
  if (m == linear) {
    r.aba = q::exact_cubic_response(p, input(), kRate);
    r.profile = q::suppress_drift(q::exact_cubic_inverse(p, r.aba, kRate), kRate, io.highpass);
  } else {
    r.aba = q::simulate(p, input(), kRate, tight()).aba;
    q::InvertOptions t = io;
    t.integrator = tight();
    t.integrator.exact_wheel = false;  // independent of the default's exact wheel
    r.profile = q::invert(p, r.aba, kRate, t);
  }
  return cache.emplace(m, std::move(r)).first->second;
}

void report(benchmark::State& state, int m, int v, const Eigen::VectorXd& got,
            const Eigen::VectorXd& ref, long steps) {
  state.counters["journey_x"] = benchmark::Counter(
      kSeconds * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["steps_per_sample"] = static_cast<double>(steps) / static_cast<double>(got.size());
  state.counters["rel_err"] = q::rel_rms(got, ref);
  state.SetLabel(std::string(kModelNames[m]) + " " + kVariantNames[v]);
}

// args: model, variant
void Simulate(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0)), v = static_cast<int>(state.range(1));
  const Eigen::VectorXd& u = input();
  const Reference& ref = reference(m);
  Eigen::MatrixXd y;
  long steps = 0;
  for (auto _ : state) {
    auto k = q::simulate_kernel(model(m), kRate, options(v), false);
    y = rtw::stage::run_kernel(*k, u);
    steps = q::integrator_steps(*k);
    benchmark::DoNotOptimize(y.data());
  }
  report(state, m, v, y.col(0), ref.aba, steps);
}

void Invert(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0)), v = static_cast<int>(state.range(1));
  const Reference& ref = reference(m);
  q::InvertOptions o;
  o.integrator = options(v, true);
  Eigen::MatrixXd u;
  long steps = 0;
  for (auto _ : state) {
    auto k = q::invert_kernel(model(m), kRate, o, 1);
    u = rtw::stage::run_kernel(*k, ref.aba);
    steps = q::integrator_steps(*k);
    benchmark::DoNotOptimize(u.data());
  }
  report(state, m, v, u.col(0), ref.profile, steps);
}

// What sets CVODE's step: the same red profile (sines up to 1 kHz) sampled at 20 625, 41 250
// and 82 500 Hz, simulated (LTI, defaults). If the cubic interpolant's joins (its second
// derivative jumps at every sample) limited the step, the steps per second of journey would
// fall as the samples come closer and the joins' jumps shrink; if the dynamics and the
// profile's content do, they stay. Counter steps_per_second.
void StepsVsRate(benchmark::State& state) {
  const double rate = static_cast<double>(state.range(0)), seconds = 5;
  const Eigen::VectorXd u = q::red_profile(static_cast<Eigen::Index>(rate * seconds), rate);
  long steps = 0;
  for (auto _ : state) {
    auto k = q::simulate_kernel(model(linear), rate, q::IntegratorOptions{}, false);
    benchmark::DoNotOptimize(rtw::stage::run_kernel(*k, u).data());
    steps = q::integrator_steps(*k);
  }
  state.counters["steps_per_second"] = static_cast<double>(steps) / seconds;
  state.counters["journey_x"] = benchmark::Counter(
      seconds * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void Fit(benchmark::State& state) {
  const double rate = static_cast<double>(state.range(0)), seconds = 5;
  Eigen::VectorXd u = q::red_profile(static_cast<Eigen::Index>(rate * seconds), rate);
  q::IntegratorOptions ex;
  ex.method = q::Method::exact;
  Eigen::VectorXd y = q::simulate(q::example(), u, rate, ex).aba;
  q::QuarterCarParams start = q::example();
  start.m_s *= 3, start.k_s /= 3, start.c *= 3, start.k_us /= 3;
  for (auto _ : state) benchmark::DoNotOptimize(q::fit(u, y, rate, start).rmse);
  state.counters["journey_x"] = benchmark::Counter(
      seconds * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// The smoother on 35 s at 2 667 Hz shaped like a study journey: 2 s standing, 10 s accelerating
// at 0.7 m/s^2 to 7 m/s, 13 s cruising, 10 s braking. Its cost is the steady states of the speed
// bins it passes (about 200: 1 % steps from 1 m/s, 0.1 m/s below) and the samples; the ABA's
// values do not matter to it.
// Arg: 0 the default (steady state), 1 --exact. Counter journey_x.
void Smooth(benchmark::State& state) {
  const double rate = 2667, seconds = 35;
  const auto n = static_cast<Eigen::Index>(rate * seconds);
  Eigen::VectorXd speed(n), aba = q::red_profile(n, rate) * 1e3;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / rate;
    speed[i] = t < 2 ? 0 : t < 12 ? 0.7 * (t - 2) : t < 25 ? 7 : std::max(0.0, 7 - 0.7 * (t - 25));
  }
  q::SmootherModel m;
  m.vehicle = q::example();
  m.sensor.highpass = {0.318, 0.1};
  m.support.level = 0.1;
  q::SmootherOptions o;
  o.exact = state.range(0) == 1;
  for (auto _ : state) benchmark::DoNotOptimize(q::smooth(m, aba, speed, rate, o).profile.data());
  state.counters["journey_x"] = benchmark::Counter(
      seconds * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// Every model with CVODE's defaults, the LTI model exactly; the alternatives on the LTI and the
// Hertz model.
void methods(benchmark::internal::Benchmark* b) {
  b->ArgNames({"model", "method"});
  for (int m = linear; m <= all; ++m) b->Args({m, defaults});
  b->Args({linear, exact});
}
// invert: also the four-state formulation (all four states in CVODE) on every model.
void invert_methods(benchmark::internal::Benchmark* b) {
  methods(b);
  for (int m = linear; m <= all; ++m) b->Args({m, four_states});
}
void alternatives(benchmark::internal::Benchmark* b) {
  b->ArgNames({"model", "method"});
  for (int m : {int{linear}, int{hertz}})
    for (int v : {int{bdf_dense}, int{bdf_band}, int{adams_dense}, int{loose}, int{tight_tol},
                  int{max_order_4}})
      b->Args({m, v});
}

BENCHMARK(Simulate)->Apply(methods)->Unit(benchmark::kMillisecond);
BENCHMARK(Invert)->Apply(invert_methods)->Unit(benchmark::kMillisecond);
BENCHMARK(Simulate)->Name("SimulateAlt")->Apply(alternatives)->Unit(benchmark::kMillisecond);
BENCHMARK(Invert)->Name("InvertAlt")->Apply(alternatives)->Unit(benchmark::kMillisecond);
BENCHMARK(StepsVsRate)->Arg(20625)->Arg(41250)->Arg(82500)->Unit(benchmark::kMillisecond);
BENCHMARK(Fit)->Arg(2667)->Arg(20625)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(Smooth)->ArgName("exact")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
