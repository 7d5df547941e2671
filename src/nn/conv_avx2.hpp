// Internal to src/nn: the AVX2 + FMA forward convolution (conv_avx2.cpp).
#pragma once

namespace rtw::nn::detail {

// CPU support, unless the environment sets RTW_NO_AVX2=1.
bool avx2_available();

// out(t, o) = bias[o] + sum_c sum_j wt[(c*kernel + j)*cout + o] * xp(t + j*dilation, c) for t in
// [0, rows), rows a multiple of 16. xp is column-major with leading dimension ldx and already
// padded (xp row t + pad is input sample t); out is column-major with leading dimension ldo.
void conv_forward_avx2(const float* xp, long ldx, long rows, int cin, int kernel, int dilation,
                       const float* wt, int cout, const float* bias, float* out, long ldo);

// dw(o, c*kernel + j) += sum over t in [0, rows) of dz(t, o) * xp(t + j*dilation, c): the weight
// gradient. rows a multiple of 8; dz column-major (ldz), zero in rows past the signal; dw is
// column-major cout x (cin*kernel), i.e. the layer's weight matrix.
void conv_wgrad_avx2(const float* xp, long ldx, long rows, int cin, int kernel, int dilation,
                     const float* dz, long ldz, int cout, float* dw);

// out[i] = tanh(in[i]) by Eigen's rational approximation, 8 lanes at a time.
void tanh_avx2(const float* in, float* out, long n);

}  // namespace rtw::nn::detail
