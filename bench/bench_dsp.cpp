// Samples per second of the dsp kernels on 10 million samples (Google Benchmark). Whole-command
// ratios against SciPy and cat: bench/dsp_vs_scipy.sh.
#include <benchmark/benchmark.h>

#include "rtw/dsp/channels.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/dsp/resample.hpp"

namespace {

constexpr Eigen::Index kSamples = 10'000'000;

const Eigen::VectorXd& signal() {
  static const Eigen::VectorXd x = Eigen::VectorXd::Random(kSamples);
  return x;
}

void BM_ZeroPhaseBandpass(benchmark::State& state) {
  const auto sos = rtw::dsp::design_butterworth(2, rtw::dsp::BandType::bandpass, {1, 1000}, 20625);
  rtw::dsp::ZeroPhaseFilter::Options o;
  o.threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    rtw::dsp::ZeroPhaseFilter f(sos, 1, o);
    for (Eigen::Index i = 0; i < kSamples; i += 65536)
      benchmark::DoNotOptimize(
          f.push(signal().segment(i, std::min<Eigen::Index>(65536, kSamples - i))));
    benchmark::DoNotOptimize(f.finish());
  }
  state.SetItemsProcessed(state.iterations() * kSamples);
}
BENCHMARK(BM_ZeroPhaseBandpass)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2)
    ->UseRealTime();

void BM_WholeSignalFiltfilt(benchmark::State& state) {
  const auto sos = rtw::dsp::design_butterworth(2, rtw::dsp::BandType::bandpass, {1, 1000}, 20625);
  for (auto _ : state) benchmark::DoNotOptimize(rtw::dsp::filtfilt(sos, signal()));
  state.SetItemsProcessed(state.iterations() * kSamples);
}
BENCHMARK(BM_WholeSignalFiltfilt)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

void BM_Causal(benchmark::State& state) {
  const auto sos = rtw::dsp::design_butterworth(2, rtw::dsp::BandType::bandpass, {1, 1000}, 20625);
  Eigen::MatrixXd x = signal();
  for (auto _ : state) {
    rtw::dsp::CausalFilter f(sos, 1);
    f.process(x);
    benchmark::DoNotOptimize(x.data());
  }
  state.SetItemsProcessed(state.iterations() * kSamples);
}
BENCHMARK(BM_Causal)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

void BM_Resample20625To2667(benchmark::State& state) {
  for (auto _ : state) {
    rtw::dsp::PolyphaseResampler r(889, 6875, 1, {}, static_cast<int>(state.range(0)));
    for (Eigen::Index i = 0; i < kSamples; i += 65536)
      benchmark::DoNotOptimize(
          r.push(signal().segment(i, std::min<Eigen::Index>(65536, kSamples - i))));
    benchmark::DoNotOptimize(r.finish());
  }
  state.SetItemsProcessed(state.iterations() * kSamples);
}
BENCHMARK(BM_Resample20625To2667)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2)
    ->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  rtw::dsp::keep_freed_memory();  // as the programs do
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
