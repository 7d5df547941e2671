// Speed of the nn concern: inference samples per second of the default encoder-decoder through
// rtw-cnn's block runner, and one training step (32 windows of 2048, forward + backward).
// RTW_BENCH_MODEL=file.rtwm benchmarks that model instead of a randomly initialised default.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <random>
#include <thread>

#include "rtw/nn/infer.hpp"
#include "rtw/nn/model.hpp"
#include "rtw/nn/train.hpp"

namespace {

// linear: the default linear paths of rtw-train beside the stacks, as long as
// rtw-train makes them at 2667 Hz: 4 s (10 668 taps, by FFT) and 0.25 s + 2 (669 taps).
rtw::nn::Model bench_model(bool linear = false) {
  if (const char* path = std::getenv("RTW_BENCH_MODEL")) return rtw::nn::load_model(path);
  auto arch = rtw::nn::parse_arch(rtw::nn::kDefaultArch);
  rtw::nn::Model m = rtw::nn::Model::make(arch, arch, rtw::nn::Activation::tanh);
  m.input_name = "aba_right";
  std::uint64_t seed = 1;
  rtw::nn::initialise(m.encoder, seed);
  rtw::nn::initialise(m.decoder, seed);
  if (linear) {
    std::mt19937_64 rng(2);
    std::normal_distribution<float> d(0, 1e-3f);
    for (auto [net, taps] : {std::pair{&m.encoder, 10668}, {&m.decoder, 669}}) {
      rtw::nn::LinearPath<float> p;
      p.g.resize(taps);
      for (int j = 0; j < taps; ++j) p.g(j) = d(rng);
      p.lead = taps / 2;
      net->set_linear(p);
    }
  }
  return m;
}

rtw::Frames noise(Eigen::Index n) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> d;
  rtw::Frames f(n, 1);
  for (Eigen::Index i = 0; i < n; ++i) f(i, 0) = d(rng);
  return f;
}

// Args: samples, threads, mode (0 encode, 2 both), linear (0 the paper's plain networks, 1 with
// the linear paths: the old and the new default network in one run).
void BM_Inference(benchmark::State& state) {
  const rtw::nn::Model m = bench_model(state.range(3) != 0);
  const rtw::Frames in = noise(state.range(0));
  rtw::Header h = rtw::Header::make(1, rtw::Domain::time, m.rate);
  h.set_channels({m.input_name}, {"m/s^2"});
  rtw::nn::RunOptions o;
  o.threads = static_cast<int>(state.range(1));
  o.mode = state.range(2) == 0 ? rtw::nn::Mode::encode : rtw::nn::Mode::both;
  for (auto _ : state) {
    rtw::nn::Runner r(m, h, o);
    for (Eigen::Index s = 0; s < in.rows(); s += rtw::kBlockFrames)
      benchmark::DoNotOptimize(
          r.push(in.middleRows(s, std::min(rtw::kBlockFrames, in.rows() - s))));
    benchmark::DoNotOptimize(r.finish());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_Inference)
    ->ArgNames({"samples", "threads", "both", "linear"})
    ->Args({1 << 18, 1, 2, 0})
    ->Args({1 << 18, 1, 2, 1})
    ->Args({1 << 18, 2, 2, 0})
    ->Args({1 << 18, 2, 2, 1})
    ->Args({1 << 18, 1, 0, 0})
    ->Args({1 << 18, 1, 0, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The encoder's forward pass alone, with the AVX2 kernel (simd 1, where the CPU has it) or
// im2col + Eigen (simd 0).
void BM_EncoderForward(benchmark::State& state) {
  const rtw::nn::Model m = bench_model();
  const rtw::nn::Mat<float> x = noise(state.range(0)).cast<float>();
  rtw::nn::set_simd_forward(state.range(1) != 0);
  for (auto _ : state) benchmark::DoNotOptimize(m.encoder.forward(x));
  rtw::nn::set_simd_forward(true);
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_EncoderForward)
    ->ArgNames({"samples", "simd"})
    ->Args({16384, 0})
    ->Args({16384, 1})
    ->Unit(benchmark::kMillisecond);

// One optimiser step's gradient work: 32 windows of 2048 samples, the three loss terms.
void BM_TrainBatch(benchmark::State& state) {
  const rtw::nn::Model m = bench_model();
  const int threads = static_cast<int>(state.range(0));
  const rtw::nn::LossConfig cfg{.decoder_weight = 0.5, .physics_weight = 0.5, .k = 50, .offset = 0};
  const rtw::Frames x = noise(2048);
  const rtw::nn::Vec<float> a = x.col(0).cast<float>(), u = (0.5 * x.col(0)).cast<float>();
  std::vector<float> g(static_cast<std::size_t>(m.parameter_count()) * 32);
  for (auto _ : state) {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        for (int i = t; i < 32; i += threads) {
          float* gi = g.data() + static_cast<std::size_t>(i) * m.parameter_count();
          benchmark::DoNotOptimize(rtw::nn::window_loss<float>(m.encoder, m.decoder, cfg, a, u, gi,
                                                               gi + m.encoder.parameter_count()));
        }
      });
    for (auto& p : pool) p.join();
  }
  state.SetItemsProcessed(state.iterations() * 32 * 2048);
}
BENCHMARK(BM_TrainBatch)
    ->ArgNames({"threads"})
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
