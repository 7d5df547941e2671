// The float forward convolution with AVX2 + FMA, chosen at run time (the build keeps the default
// flags, so the rest of librtw runs on any x86-64). Only this file's own functions carry the
// target attribute; it includes no Eigen, so no inline template is compiled twice with different
// instruction sets.
#include "conv_avx2.hpp"

#include <cstdlib>
#include <vector>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define RTW_HAVE_AVX2_KERNEL 1
#endif

namespace rtw::nn::detail {

#ifdef RTW_HAVE_AVX2_KERNEL

namespace {

// 16 time samples x NO outputs per step. The accumulators are named variables (not an array),
// so that GCC keeps all 12 in registers; taps are flattened into one loop over precomputed
// offsets of the padded input.
// The register-blocking macros read best one output per line.
// clang-format off
template <int NO>
__attribute__((target("avx2,fma"))) void block(const float* xp, const long* offsets, int taps,
                                               const float* wt, int cout, const float* bias,
                                               long t0, float* out, long ldo) {
#define RTW_ACC(o) \
  __m256 a##o##0 = _mm256_set1_ps(NO > o ? bias[NO > o ? o : 0] : 0), a##o##1 = a##o##0;
  RTW_ACC(0) RTW_ACC(1) RTW_ACC(2) RTW_ACC(3) RTW_ACC(4) RTW_ACC(5)
#undef RTW_ACC
  const float* x = xp + t0;
  for (int k = 0; k < taps; ++k, wt += cout) {
    const __m256 x0 = _mm256_loadu_ps(x + offsets[k]);
    const __m256 x1 = _mm256_loadu_ps(x + offsets[k] + 8);
#define RTW_FMA(o)                                \
  if constexpr (NO > o) {                         \
    const __m256 w = _mm256_broadcast_ss(wt + o); \
    a##o##0 = _mm256_fmadd_ps(x0, w, a##o##0);    \
    a##o##1 = _mm256_fmadd_ps(x1, w, a##o##1);    \
  }
    RTW_FMA(0) RTW_FMA(1) RTW_FMA(2) RTW_FMA(3) RTW_FMA(4) RTW_FMA(5)
#undef RTW_FMA
  }
#define RTW_STORE(o)                                   \
  if constexpr (NO > o) {                              \
    _mm256_storeu_ps(out + o * ldo + t0, a##o##0);     \
    _mm256_storeu_ps(out + o * ldo + t0 + 8, a##o##1); \
  }
  RTW_STORE(0) RTW_STORE(1) RTW_STORE(2) RTW_STORE(3) RTW_STORE(4) RTW_STORE(5)
#undef RTW_STORE
}

// clang-format on
using BlockFn = void (*)(const float*, const long*, int, const float*, int, const float*, long,
                         float*, long);
constexpr BlockFn kBlocks[] = {nullptr, block<1>, block<2>, block<3>, block<4>, block<5>, block<6>};

// Eigen's rational tanh (MathFunctionsImpl.h, generic_fast_tanh_float, FMA constants), 8 lanes.
__attribute__((target("avx2,fma"))) __m256 tanh8(__m256 a) {
  const __m256 c = _mm256_set1_ps(7.99881172180175781f);
  const __m256 x = _mm256_max_ps(_mm256_min_ps(a, c), _mm256_sub_ps(_mm256_setzero_ps(), c));
  const __m256 abs = _mm256_andnot_ps(_mm256_set1_ps(-0.0f), a);
  const __m256 tiny = _mm256_cmp_ps(abs, _mm256_set1_ps(0.0004f), _CMP_LT_OQ);
  const __m256 x2 = _mm256_mul_ps(x, x);
  __m256 p = _mm256_fmadd_ps(x2, _mm256_set1_ps(-2.76076847742355e-16f),
                             _mm256_set1_ps(2.00018790482477e-13f));
  p = _mm256_fmadd_ps(x2, p, _mm256_set1_ps(-8.60467152213735e-11f));
  p = _mm256_fmadd_ps(x2, p, _mm256_set1_ps(5.12229709037114e-08f));
  p = _mm256_fmadd_ps(x2, p, _mm256_set1_ps(1.48572235717979e-05f));
  p = _mm256_fmadd_ps(x2, p, _mm256_set1_ps(6.37261928875436e-04f));
  p = _mm256_fmadd_ps(x2, p, _mm256_set1_ps(4.89352455891786e-03f));
  p = _mm256_mul_ps(x, p);
  __m256 q = _mm256_fmadd_ps(x2, _mm256_set1_ps(1.19825839466702e-06f),
                             _mm256_set1_ps(1.18534705686654e-04f));
  q = _mm256_fmadd_ps(x2, q, _mm256_set1_ps(2.26843463243900e-03f));
  q = _mm256_fmadd_ps(x2, q, _mm256_set1_ps(4.89352518554385e-03f));
  return _mm256_blendv_ps(_mm256_div_ps(p, q), x, tiny);
}

__attribute__((target("avx2,fma"))) float hsum(__m256 v) {
  __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  s = _mm_add_ss(s, _mm_shuffle_ps(s, s, 1));
  return _mm_cvtss_f32(s);
}

// dw(o, k) += sum_t dz(t, o) * xp(t + offsets[k]) for NO outputs and 2 taps at a time.
template <int NO>
__attribute__((target("avx2,fma"))) void wgrad_block(const float* xp, const long* offsets, int k0,
                                                     int nk, const float* dz, long ldz, long rows,
                                                     float* dw, long lddw) {
  __m256 acc[NO][2];
  for (int o = 0; o < NO; ++o) acc[o][0] = acc[o][1] = _mm256_setzero_ps();
  const float* x0 = xp + offsets[k0];
  const float* x1 = xp + offsets[k0 + (nk > 1 ? 1 : 0)];
  for (long t = 0; t < rows; t += 8) {
    const __m256 a = _mm256_loadu_ps(x0 + t), b = _mm256_loadu_ps(x1 + t);
    for (int o = 0; o < NO; ++o) {
      const __m256 d = _mm256_loadu_ps(dz + o * ldz + t);
      acc[o][0] = _mm256_fmadd_ps(d, a, acc[o][0]);
      acc[o][1] = _mm256_fmadd_ps(d, b, acc[o][1]);
    }
  }
  for (int o = 0; o < NO; ++o) {
    dw[o + static_cast<long>(k0) * lddw] += hsum(acc[o][0]);
    if (nk > 1) dw[o + static_cast<long>(k0 + 1) * lddw] += hsum(acc[o][1]);
  }
}

using WgradFn = void (*)(const float*, const long*, int, int, const float*, long, long, float*,
                         long);
constexpr WgradFn kWgrad[] = {nullptr,        wgrad_block<1>, wgrad_block<2>, wgrad_block<3>,
                              wgrad_block<4>, wgrad_block<5>, wgrad_block<6>};

}  // namespace

void conv_wgrad_avx2(const float* xp, long ldx, long rows, int cin, int kernel, int dilation,
                     const float* dz, long ldz, int cout, float* dw) {
  std::vector<long> offsets(static_cast<std::size_t>(cin) * kernel);
  for (int c = 0; c < cin; ++c)
    for (int j = 0; j < kernel; ++j)
      offsets[c * kernel + j] = c * ldx + static_cast<long>(j) * dilation;
  const int taps = cin * kernel;
  for (int o0 = 0; o0 < cout; o0 += 6) {
    const int no = cout - o0 < 6 ? cout - o0 : 6;
    for (int k0 = 0; k0 < taps; k0 += 2)
      kWgrad[no](xp, offsets.data(), k0, taps - k0 < 2 ? 1 : 2, dz + o0 * ldz, ldz, rows, dw + o0,
                 cout);
  }
}

__attribute__((target("avx2,fma"))) void tanh_avx2(const float* in, float* out, long n) {
  long i = 0;
  for (; i + 8 <= n; i += 8) _mm256_storeu_ps(out + i, tanh8(_mm256_loadu_ps(in + i)));
  if (i < n) {
    float buf[8] = {};
    for (long k = i; k < n; ++k) buf[k - i] = in[k];
    _mm256_storeu_ps(buf, tanh8(_mm256_loadu_ps(buf)));
    for (long k = i; k < n; ++k) out[k] = buf[k - i];
  }
}

bool avx2_available() {
  static const bool ok = [] {
    if (const char* e = std::getenv("RTW_NO_AVX2"); e && *e && *e != '0') return false;
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }();
  return ok;
}

void conv_forward_avx2(const float* xp, long ldx, long rows, int cin, int kernel, int dilation,
                       const float* wt, int cout, const float* bias, float* out, long ldo) {
  // Tap c*kernel + j reads the padded input at column c, shifted by j*dilation.
  std::vector<long> offsets(static_cast<std::size_t>(cin) * kernel);
  for (int c = 0; c < cin; ++c)
    for (int j = 0; j < kernel; ++j)
      offsets[c * kernel + j] = c * ldx + static_cast<long>(j) * dilation;
  const int taps = cin * kernel;
  // Time outermost, so each 16-sample stripe of the input stays in L1 for every output block.
  for (long t0 = 0; t0 < rows; t0 += 16)
    for (int o0 = 0; o0 < cout; o0 += 6) {
      const int no = cout - o0 < 6 ? cout - o0 : 6;
      // wt is (cin*kernel) x cout row-major; the block reads outputs o0.. of each row.
      kBlocks[no](xp, offsets.data(), taps, wt + o0, cout, bias + o0, t0, out + o0 * ldo, ldo);
    }
}

#else

bool avx2_available() {
  return false;
}
void conv_forward_avx2(const float*, long, long, int, int, int, const float*, int, const float*,
                       float*, long) {}
void tanh_avx2(const float*, float*, long) {}
void conv_wgrad_avx2(const float*, long, long, int, int, int, const float*, long, int, float*) {}

#endif

}  // namespace rtw::nn::detail
