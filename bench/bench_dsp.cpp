// Samples per second of the dsp kernels on 10 million samples (Google Benchmark), and the FFT
// (dsp/fft.hpp, Eigen's) against OpenCV's DFT, the other library it could have been built on.
// Whole-command ratios against SciPy and cat: bench/dsp_vs_scipy.sh.
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>

#include "rtw/dsp/channels.hpp"
#include "rtw/dsp/fft.hpp"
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

// A real forward and inverse transform of state.range(0) points: dsp::rfft / irfft.
void BM_FftRoundTrip(benchmark::State& state) {
  const Eigen::Index n = state.range(0);
  const Eigen::VectorXd x = signal().head(n);
  for (auto _ : state) benchmark::DoNotOptimize(rtw::dsp::irfft(rtw::dsp::rfft(x), n));
  state.SetItemsProcessed(state.iterations() * n);
}

// The same by OpenCV's DFT in its packed (CCS) layout, as the callers used it before.
void BM_OpenCvDftRoundTrip(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const cv::Mat x(1, n, CV_64F, const_cast<double*>(signal().data()));
  cv::Mat s, y;
  for (auto _ : state) {
    cv::dft(x, s);
    cv::dft(s, y, cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
    benchmark::DoNotOptimize(y.data);
  }
  state.SetItemsProcessed(state.iterations() * n);
}

// 4096 and 4320: overlap-save blocks (fast_size and OpenCV's optimal size of 4097 differ);
// 4100 = 4 x 5^2 x 41: a length that is not fast;
// 2^14..2^20: whole-signal correlations and spectral filters.
void fft_sizes(benchmark::internal::Benchmark* b) {
  for (int n : {4096, 4100, 4320, 16384, 65536, 1 << 20}) b->Arg(n);
}
BENCHMARK(BM_FftRoundTrip)->Apply(fft_sizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OpenCvDftRoundTrip)->Apply(fft_sizes)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  rtw::dsp::keep_freed_memory();  // as the programs do
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
