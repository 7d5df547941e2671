// The nn concern: gradients against finite differences, the .rtwm file, streaming inference
// against whole-signal inference, and training that reaches a stated loss.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <random>

#include "rtw/dsp/fir.hpp"
#include "rtw/error.hpp"
#include "rtw/nn/infer.hpp"
#include "rtw/nn/model.hpp"
#include "rtw/nn/parallel.hpp"
#include "rtw/nn/train.hpp"
#include "rtw/qcar/operator.hpp"
#include "test_util.hpp"

namespace rtw::nn {
namespace {

using test::TempFile;

Mat<double> random_mat(Eigen::Index r, Eigen::Index c, std::mt19937_64& rng, double scale = 1) {
  std::normal_distribution<double> n(0, scale);
  Mat<double> m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = n(rng);
  return m;
}

void randomise(Network<double>& net, std::mt19937_64& rng, double scale) {
  for (auto& l : net.layers()) {
    l.w = random_mat(l.w.rows(), l.w.cols(), rng, scale);
    l.b = random_mat(l.b.size(), 1, rng, scale);
  }
}

// Central finite difference of f at x along coordinate i.
template <typename F>
double fd(F&& f, double* x, double h = 1e-6) {
  const double x0 = *x;
  *x = x0 + h;
  const double fp = f();
  *x = x0 - h;
  const double fm = f();
  *x = x0;
  return (fp - fm) / (2 * h);
}

void expect_close(double analytic, double numeric, double tol, const std::string& what) {
  EXPECT_NEAR(analytic, numeric, tol * std::max(1.0, std::abs(numeric))) << what;
}

// The gradient g of loss() with respect to net's parameters against finite differences.
template <typename Loss>
void expect_gradient(Network<double>& net, const std::vector<double>& g, Loss&& loss,
                     const std::string& name) {
  std::vector<double> p(net.parameter_count());
  net.get_parameters(p.data());
  for (std::size_t i = 0; i < p.size(); ++i) {
    auto f = [&] {
      net.set_parameters(p.data());
      return loss();
    };
    expect_close(g[i], fd(f, &p[i]), 1e-6, name + " parameter " + std::to_string(i));
  }
  net.set_parameters(p.data());
}

class LayerGradient : public ::testing::TestWithParam<Activation> {};

TEST_P(LayerGradient, MatchesFiniteDifferences) {
  std::mt19937_64 rng(7);
  Conv1d<double> l;
  l.in = 3, l.out = 4, l.kernel = 5, l.dilation = 2, l.act = GetParam();
  l.w = random_mat(4, 15, rng, 0.4);
  l.b = random_mat(4, 1, rng, 0.4);
  Mat<double> x = random_mat(23, 3, rng);
  const Mat<double> R = random_mat(23, 4, rng);  // L = sum(R .* y)
  auto loss = [&] { return (conv_forward(l, x).array() * R.array()).sum(); };
  Mat<double> pre;
  conv_forward(l, x, &pre);
  Mat<double> dw = Mat<double>::Zero(4, 15);
  Vec<double> db = Vec<double>::Zero(4);
  Mat<double> dx = conv_backward(l, x, pre, R, dw, db);
  for (Eigen::Index i = 0; i < l.w.size(); ++i)
    expect_close(dw.data()[i], fd(loss, &l.w.data()[i]), 1e-6, "w " + std::to_string(i));
  for (Eigen::Index i = 0; i < l.b.size(); ++i)
    expect_close(db(i), fd(loss, &l.b(i)), 1e-6, "b " + std::to_string(i));
  for (Eigen::Index i = 0; i < x.size(); ++i)
    expect_close(dx.data()[i], fd(loss, &x.data()[i]), 1e-6, "x " + std::to_string(i));
}

INSTANTIATE_TEST_SUITE_P(AllActivations, LayerGradient,
                         ::testing::Values(Activation::linear, Activation::tanh, Activation::relu,
                                           Activation::elu, Activation::gelu),
                         [](const auto& info) { return to_string(info.param); });

TEST(Conv1d, SamePaddingMatchesADirectSum) {
  // y[t, o] = b[o] + sum_c sum_j w[o, c, j] x[t + (j - (k-1)/2) d, c], zero outside.
  std::mt19937_64 rng(3);
  Conv1d<double> l;
  l.in = 2, l.out = 3, l.kernel = 3, l.dilation = 3;
  l.w = random_mat(3, 6, rng);
  l.b = random_mat(3, 1, rng);
  Mat<double> x = random_mat(10, 2, rng);
  Mat<double> y = conv_forward(l, x);
  for (int t = 0; t < 10; ++t)
    for (int o = 0; o < 3; ++o) {
      double s = l.b(o);
      for (int c = 0; c < 2; ++c)
        for (int j = 0; j < 3; ++j) {
          int u = t + (j - 1) * 3;
          if (u >= 0 && u < 10) s += l.w(o, c * 3 + j) * x(u, c);
        }
      EXPECT_NEAR(y(t, o), s, 1e-12);
    }
}

TEST(Conv1d, Avx2KernelMatchesTheGenericPath) {
  // Where the CPU has AVX2 + FMA the float forward pass uses a direct kernel; it must agree with
  // im2col + Eigen (float rounding only) for every shape: outputs not a multiple of the 6-wide
  // block, lengths not a multiple of 16 and shorter than the padding.
  std::mt19937_64 rng(21);
  for (auto [in, out, k, d] : {std::tuple{1, 16, 9, 1},
                               {16, 16, 9, 8},
                               {16, 1, 9, 1},
                               {3, 7, 5, 3},
                               {5, 13, 3, 2},
                               {2, 6, 1, 1}})
    for (Eigen::Index T : {1, 5, 16, 17, 100, 1000})
      for (Activation act : {Activation::tanh, Activation::gelu, Activation::linear}) {
        Conv1d<float> l;
        l.in = in, l.out = out, l.kernel = k, l.dilation = d, l.act = act;
        l.w = random_mat(out, in * k, rng, 0.3).cast<float>();
        l.b = random_mat(out, 1, rng, 0.3).cast<float>();
        const Mat<float> x = random_mat(T, in, rng).cast<float>();
        set_simd_forward(false);
        const Mat<float> ref = conv_forward(l, x);
        set_simd_forward(true);
        const Mat<float> got = conv_forward(l, x);
        ASSERT_EQ(got.rows(), T);
        ASSERT_EQ(got.cols(), out);
        EXPECT_LT((got - ref).cwiseAbs().maxCoeff(), 1e-5f) << in << " " << out << " " << T;
        // The backward pass (dx by the transposed convolution on the vector path).
        Mat<float> pre;
        conv_forward(l, x, &pre);
        const Mat<float> dy = random_mat(T, out, rng).cast<float>();
        Mat<float> dw[2] = {Mat<float>::Zero(out, in * k), Mat<float>::Zero(out, in * k)};
        Vec<float> db[2] = {Vec<float>::Zero(out), Vec<float>::Zero(out)};
        Mat<float> dx[2];
        for (int simd : {0, 1}) {
          set_simd_forward(simd == 1);
          dx[simd] = conv_backward(l, x, pre, dy, dw[simd], db[simd]);
        }
        set_simd_forward(true);
        const float scale = 1e-5f * static_cast<float>(T);
        EXPECT_LT((dx[1] - dx[0]).cwiseAbs().maxCoeff(), 1e-5f * in * k) << in << " " << out;
        EXPECT_LT((dw[1] - dw[0]).cwiseAbs().maxCoeff(), scale) << in << " " << out << " " << T;
        EXPECT_LT((db[1] - db[0]).cwiseAbs().maxCoeff(), scale) << in << " " << out << " " << T;
      }
}

TEST(Loss, WholeLossGradientWithAllThreeTerms) {
  std::mt19937_64 rng(11);
  const auto arch = parse_arch("4:5:1,3:3:2,1:3:1");
  Network<double> enc(1, arch, Activation::tanh),
      dec(1, parse_arch("3:3:1,1:5:2"), Activation::gelu);
  randomise(enc, rng, 0.5);
  randomise(dec, rng, 0.5);
  LossConfig cfg{.decoder_weight = 0.7, .physics_weight = 0.3, .k = 2.5, .offset = 0.1};
  Vec<double> a = random_mat(40, 1, rng), u = random_mat(40, 1, rng);
  auto loss = [&] { return window_loss<double>(enc, dec, cfg, a, u, nullptr, nullptr).total; };
  std::vector<double> ge(enc.parameter_count(), 0.0), gd(dec.parameter_count(), 0.0);
  LossTerms t = window_loss<double>(enc, dec, cfg, a, u, ge.data(), gd.data());
  EXPECT_GT(t.profile, 0);
  EXPECT_GT(t.decoder, 0);
  EXPECT_GT(t.physics, 0);
  EXPECT_NEAR(t.total, t.profile + 0.7 * t.decoder + 0.3 * t.physics, 1e-12);
  expect_gradient(enc, ge, loss, "encoder");
  expect_gradient(dec, gd, loss, "decoder");
}

TEST(Loss, PhysicsTermIsTheSecondDerivative) {
  // An encoder that is the identity (one linear 1x1 layer with weight 1) returns u_hat = a, so
  // with a = sin(w t) the physics residual is k*D2(a) + offset - a: zero when k*D2 = identity,
  // i.e. k = -1 / (2 - 2 cos w).
  Network<double> enc(1, parse_arch("1:1:1"), Activation::tanh), dec = enc;
  enc.layers()[0].w(0, 0) = 1;
  dec.layers()[0].w(0, 0) = 1;
  const double w = 0.3;
  Vec<double> a(50), u(50);
  for (int t = 0; t < 50; ++t) a(t) = u(t) = std::sin(w * t);
  LossConfig cfg{
      .decoder_weight = 1, .physics_weight = 1, .k = -1 / (2 - 2 * std::cos(w)), .offset = 0};
  LossTerms L = window_loss<double>(enc, dec, cfg, a, u, nullptr, nullptr);
  EXPECT_NEAR(L.profile, 0, 1e-15);
  EXPECT_NEAR(L.decoder, 0, 1e-15);
  EXPECT_NEAR(L.physics, 0, 1e-20);
  cfg.k *= 2;  // residual = a, mean square over the 48 interior samples
  double ms = 0;
  for (int t = 1; t < 49; ++t) ms += a(t) * a(t) / 48;
  EXPECT_NEAR(window_loss<double>(enc, dec, cfg, a, u, nullptr, nullptr).physics, ms, 1e-12);
}

TEST(Loss, GradientWithTheQuarterCarPhysics) {
  // The quarter car's term started `warmup` samples before the window, its gradient by the
  // operator's adjoint; the window's context reaches the warm-up.
  std::mt19937_64 rng(13);
  Network<double> enc(1, parse_arch("3:5:1,1:3:2"), Activation::tanh),
      dec(1, parse_arch("3:3:1,1:3:1"), Activation::elu);
  randomise(enc, rng, 0.5);
  randomise(dec, rng, 0.5);
  LossConfig cfg{.decoder_weight = 0.7, .physics_weight = 0.3, .k = 1e-4, .offset = 0.1};
  cfg.vehicle = std::make_shared<const qcar::QuarterCarOperator>(qcar::example(), 2667.0);
  cfg.warmup = 30;
  const Eigen::Index T = 60, c = enc.receptive_half() + cfg.warmup;
  Vec<double> a = random_mat(T + 2 * c, 1, rng), u = random_mat(T, 1, rng);
  const Vec<double> mask = Vec<double>::Ones(T);
  auto loss = [&] {
    return window_loss<double>(enc, dec, cfg, a, c, u, mask, nullptr, nullptr).total;
  };
  std::vector<double> ge(enc.parameter_count(), 0.0), gd(dec.parameter_count(), 0.0);
  const LossTerms t = window_loss<double>(enc, dec, cfg, a, c, u, mask, ge.data(), gd.data());
  EXPECT_GT(t.physics, 0);
  EXPECT_NEAR(t.total, t.profile + 0.7 * t.decoder + 0.3 * t.physics, 1e-12);
  expect_gradient(enc, ge, loss, "encoder");
  expect_gradient(dec, gd, loss, "decoder");
}

TEST(Loss, QuarterCarTermIsTheWholeRecordsResponseAfterTheWarmup) {
  // An identity encoder returns u_hat = its input, so the term is the mean over the window of
  // (k H(input) + offset - a)^2. Started `warmup` samples early, H there is the response of the
  // whole record (simulate, from the record's start) to within the fraction forgotten; started
  // at the window, the start from rest shows.
  Network<double> enc(1, parse_arch("1:1:1"), Activation::tanh), dec = enc;
  enc.layers()[0].w(0, 0) = 1;
  const qcar::QuarterCarParams p = qcar::example();
  LossConfig cfg{.decoder_weight = 0, .physics_weight = 1, .k = 1e-3, .offset = 0.2};
  cfg.vehicle = std::make_shared<const qcar::QuarterCarOperator>(p, 2667.0);
  cfg.warmup = cfg.vehicle->settling(0.01);
  const Eigen::Index T = 2000, c = cfg.warmup + 5;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 1);
  Vec<double> a(T + 2 * c);
  double lp = 0;  // a red signal, as a profile is
  for (Eigen::Index i = 0; i < a.size(); ++i) a(i) = lp = 0.99 * lp + g(rng);
  qcar::IntegratorOptions exact;
  exact.method = qcar::Method::exact;
  const Eigen::VectorXd y = qcar::simulate(p, a, 2667.0, exact).aba;
  double want = 0;
  for (Eigen::Index t = 0; t < T; ++t)
    want += std::pow(cfg.k * y(c + t) + cfg.offset - a(c + t), 2) / static_cast<double>(T);
  const Vec<double> u = Vec<double>::Zero(T), mask = Vec<double>::Ones(T);
  auto physics = [&] {
    return window_loss<double>(enc, dec, cfg, a, c, u, mask, nullptr, nullptr).physics;
  };
  const double warm = physics();
  EXPECT_NEAR(warm, want, 1e-3 * want);
  cfg.warmup = 0;
  EXPECT_GT(std::abs(physics() - want), 10 * std::abs(warm - want));
}

// --- the linear paths (so the network can learn a long response) ---

// A path of `taps` random taps, lead `lead`, bias 0.3.
template <typename S>
LinearPath<S> random_path(int taps, int lead, std::mt19937_64& rng) {
  LinearPath<S> p;
  p.g = random_mat(taps, 1, rng).cast<S>();
  p.lead = lead;
  p.bias = S(0.3);
  return p;
}

TEST(LinearPath, EqualsTheDirectSumOfDspFir) {
  // dsp::apply_direct is the reference FIR sum y[n] = sum_j g[j] x[n + lead - j] (x zero outside);
  // short paths run directly, long ones (over 64 taps) by FFT, on any rows of the output.
  std::mt19937_64 rng(3);
  const Mat<double> x = random_mat(700, 1, rng);
  for (auto [taps, lead] : {std::pair{9, 4}, {5, 0}, {301, 150}, {1001, 700}, {65, 64}}) {
    const LinearPath<double> p = random_path<double>(taps, lead, rng);
    const Eigen::VectorXd ref = dsp::apply_direct(p.g, lead, x.col(0));
    for (auto [off, n] : {std::pair<Eigen::Index, Eigen::Index>{0, 700}, {123, 200}, {699, 1}}) {
      const Vec<double> y = p.apply(x, off, n);
      for (Eigen::Index i = 0; i < n; ++i)
        ASSERT_NEAR(y(i), ref(off + i) + 0.3, 1e-9 * (1 + std::abs(ref(off + i))))
            << taps << " " << off << " " << i;
    }
  }
}

TEST(LinearPath, GradientsMatchFiniteDifferences) {
  std::mt19937_64 rng(4);
  for (auto [taps, lead] : {std::pair{7, 3}, {101, 30}}) {
    LinearPath<double> p = random_path<double>(taps, lead, rng);
    Mat<double> x = random_mat(150, 1, rng);
    const Eigen::Index off = 20, n = 90;
    const Vec<double> w = random_mat(n, 1, rng);  // L = w . y
    auto loss = [&] { return w.dot(p.apply(x, off, n)); };
    std::vector<double> grad(taps + 1, 0.0);
    Mat<double> dx = Mat<double>::Zero(x.rows(), 1);
    p.backward(x, off, w, grad.data(), &dx);
    for (int j = 0; j < taps; ++j)
      expect_close(grad[j], fd(loss, &p.g(j)), 1e-7, "tap " + std::to_string(j));
    expect_close(grad[taps], fd(loss, &p.bias), 1e-7, "bias");
    for (Eigen::Index t = 0; t < x.rows(); ++t)
      expect_close(dx(t, 0), fd(loss, &x(t, 0)), 1e-7, "input " + std::to_string(t));
  }
}

TEST(Loss, GradientWithLinearPathsContextAndMask) {
  // The encoder with a long (FFT) path, the decoder with a short one; the window sees its
  // context and the profile term only where the mask is 1.
  std::mt19937_64 rng(12);
  Network<double> enc(1, parse_arch("3:5:1,1:3:2"), Activation::tanh),
      dec(1, parse_arch("3:3:1,1:3:1"), Activation::elu);
  randomise(enc, rng, 0.5);
  randomise(dec, rng, 0.5);
  enc.set_linear(random_path<double>(81, 40, rng));
  dec.set_linear(random_path<double>(5, 2, rng));
  const Eigen::Index T = 60, c = enc.receptive_half() + dec.receptive_half();
  LossConfig cfg{.decoder_weight = 0.7, .physics_weight = 0.3, .k = 0.8, .offset = 0.1};
  Vec<double> a = random_mat(T + 2 * c, 1, rng), u = random_mat(T, 1, rng);
  Vec<double> mask = Vec<double>::Zero(T);
  mask.segment(10, 30).setOnes();
  auto loss = [&] {
    return window_loss<double>(enc, dec, cfg, a, c, u, mask, nullptr, nullptr).total;
  };
  std::vector<double> ge(enc.parameter_count(), 0.0), gd(dec.parameter_count(), 0.0);
  const LossTerms t = window_loss<double>(enc, dec, cfg, a, c, u, mask, ge.data(), gd.data());
  // The masked profile term is the mean over the window of the masked squared error.
  const Vec<double> uh = enc.forward_rows(Mat<double>(a), c, T).col(0);
  EXPECT_NEAR(t.profile, (uh - u).cwiseProduct(mask).squaredNorm() / T, 1e-12);
  expect_gradient(enc, ge, loss, "encoder");
  expect_gradient(dec, gd, loss, "decoder");
}

TEST(Network, ForwardRowsEqualTheWholeForward) {
  std::mt19937_64 rng(13);
  Network<double> net(1, parse_arch("4:5:1,4:3:4,1:5:2"), Activation::tanh);
  randomise(net, rng, 0.5);
  net.set_linear(random_path<double>(201, 60, rng));
  const Mat<double> x = random_mat(900, 1, rng), whole = net.forward(x);
  for (auto [off, n] :
       {std::pair<Eigen::Index, Eigen::Index>{0, 900}, {0, 10}, {450, 300}, {899, 1}})
    EXPECT_LT((net.forward_rows(x, off, n) - whole.middleRows(off, n)).cwiseAbs().maxCoeff(),
              1e-10);
}

TEST(Arch, ParsesAndRejects) {
  auto a = parse_arch("16:9:1,8:3:4,1:1:1");
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a[1], (LayerSpec{8, 3, 4}));
  EXPECT_EQ(format_arch(a), "16:9:1,8:3:4,1:1:1");
  for (const char* bad : {"", "16:9:1", "16:8:1,1:3:1", "16:9,1:3:1", "0:3:1,1:3:1", "a:3:1,1:3:1",
                          "1:3:1,,1:3:1", "1:3:1x"})
    EXPECT_THROW(parse_arch(bad), std::invalid_argument) << bad;
  EXPECT_THROW(parse_activation("sigmoid"), std::invalid_argument);
}

Model random_model(std::uint64_t seed = 5) {
  Model m =
      Model::make(parse_arch("6:5:1,6:5:3,1:3:1"), parse_arch("5:3:1,1:5:2"), Activation::tanh);
  m.rate = 2667;
  m.input_name = "aba_right";
  m.target_name = "profile_right";
  m.input = {0.1, 2.0};
  m.target = {-1e-5, 3e-4};
  m.info.emplace_back("command", "rtw-train --train 'a b.rtw'");
  initialise(m.encoder, seed);
  initialise(m.decoder, seed);
  return m;
}

// With linear paths: a long encoder path (FFT) and a short decoder path.
Model random_linear_model() {
  Model m = random_model();
  std::mt19937_64 rng(7);
  LinearPath<float> pe, pd;
  pe.g = (random_mat(1201, 1, rng) * 0.01).cast<float>();
  pe.lead = 600;
  pe.bias = 0.01f;
  pd.g = random_mat(9, 1, rng).cast<float>();
  pd.lead = 4;
  m.encoder.set_linear(pe);
  m.decoder.set_linear(pd);
  return m;
}

void expect_model_error(const std::string& bytes, const std::string& what) {
  TempFile f(bytes);
  try {
    load_model(f.path());
    FAIL() << "no error, expected '" << what << "'";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    EXPECT_EQ(e.source(), f.path());
  }
}

TEST(ModelFile, RoundTripIsExact) {
  Model m = random_model();
  TempFile f;
  save_model(m, f.path());
  Model back = load_model(f.path());
  EXPECT_EQ(serialize_model(back), serialize_model(m));
  EXPECT_EQ(back.rate, 2667);
  EXPECT_EQ(back.target.std, 3e-4);
  EXPECT_EQ(back.encoder.layers()[1].w, m.encoder.layers()[1].w);
  EXPECT_EQ(back.decoder.layers()[1].b, m.decoder.layers()[1].b);
  ASSERT_EQ(back.info.size(), 1u);
  EXPECT_EQ(back.info[0].second, "rtw-train --train 'a b.rtw'");
  EXPECT_TRUE(f.contents().starts_with("RTWM1\nformat: f32le\n"));
  EXPECT_EQ(f.contents().size(), f.contents().find("\n\n") + 2 + 4 * m.parameter_count());
}

TEST(ModelFile, LinearPathsNeedVersion2AndRoundTrip) {
  const Model m = random_linear_model();
  TempFile f;
  save_model(m, f.path());
  const std::string text = f.contents();
  EXPECT_TRUE(text.starts_with("RTWM2\nformat: f32le\n"));
  EXPECT_NE(text.find("\nencoder_linear: 1201:600\ndecoder_linear: 9:4\n"), std::string::npos);
  // Each network's layers, then its taps and bias.
  EXPECT_EQ(m.parameter_count(), random_model().parameter_count() + 1202 + 10);
  EXPECT_EQ(text.size(), text.find("\n\n") + 2 + 4 * m.parameter_count());
  const Model back = load_model(f.path());
  EXPECT_EQ(serialize_model(back), text);
  EXPECT_EQ(back.encoder.linear().g, m.encoder.linear().g);
  EXPECT_EQ(back.decoder.linear().bias, m.decoder.linear().bias);
  std::string bad = text;
  bad.replace(bad.find("encoder_linear: 1201:600"), 24, "encoder_linear: 1201:1201");
  expect_model_error(bad, "bad 'encoder_linear'");
  std::string none = text;
  none.replace(none.find("decoder_linear: 9:4"), 19, "decoder_linear: none");
  expect_model_error(none, "parameters: ");
}

TEST(ModelFile, RejectsForeignDamagedAndTruncatedFiles) {
  const std::string good = serialize_model(random_model());
  const std::size_t body = good.find("\n\n") + 2;
  expect_model_error("", "not an rtw model file");
  expect_model_error("RTW1\nchannels: 1\n\n", "not an rtw model file");
  expect_model_error(
      "\x7f"
      "ELF\x02\x01\x01",
      "not an rtw model file");
  expect_model_error("RTWM3" + good.substr(5), "unsupported model file version '3'");
  expect_model_error(good.substr(0, body - 30), "truncated model file: the header does not end");
  expect_model_error(good.substr(0, good.size() - 1), "truncated model file");
  expect_model_error(good.substr(0, body), "truncated model file: 0 weight bytes");
  expect_model_error(good + "x", "1 bytes after the weights");
  std::string flipped = good;
  flipped[body + 17] ^= 0x10;
  expect_model_error(flipped, "do not match their checksum");
  std::string bad_arch = good;
  bad_arch.replace(bad_arch.find("encoder: 6:5:1"), 14, "encoder: 6:5:2");
  expect_model_error(bad_arch, "do not match their checksum");  // same size, other meaning
  std::string more = good;
  more.replace(more.find("encoder: 6:5:1"), 14, "encoder: 7:5:1");
  expect_model_error(more, "parameters: ");
  std::string no_rate = good;
  no_rate.erase(no_rate.find("rate: "),
                no_rate.find('\n', no_rate.find("rate: ")) + 1 - no_rate.find("rate: "));
  expect_model_error(no_rate, "no 'rate' key");
  std::string bad_std = good;
  bad_std.replace(bad_std.find("input_std: 2"), 12, "input_std: 0");
  expect_model_error(bad_std, "must be positive");
}

// `text` with the header line starting `from` replaced by `to` and the checksum recomputed: a
// file another writer could have written (FNV-1a 64, its published offset basis and prime).
std::string reseal(const std::string& text, const std::string& from, const std::string& to) {
  std::string s = text;
  const std::size_t at = s.find(from);
  s.replace(at, s.find('\n', at) - at, to);
  const std::size_t sum = s.find("checksum: "), body = s.find("\n\n") + 2;
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (char c : s.substr(0, sum) + s.substr(body)) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  char line[40];
  std::snprintf(line, sizeof line, "checksum: fnv1a64:%016llx", static_cast<unsigned long long>(h));
  return s.substr(0, sum) + line + s.substr(body - 2);
}

TEST(ModelFile, AnotherSpellingOfAValueLoadsAndIsWrittenAsRtwWritesIt) {
  const std::string good = serialize_model(random_model());
  ASSERT_NE(good.find("target_std: 3e-04\n"), std::string::npos);
  const std::string other = reseal(good, "target_std: ", "target_std: 3.00e-4");
  TempFile f(other);
  const Model back = load_model(f.path());
  EXPECT_EQ(back.target.std, 3e-4);
  EXPECT_EQ(serialize_model(back), good);
  // The resealing is right: a changed value under it is read as that value.
  TempFile g(reseal(good, "target_std: ", "target_std: 4e-4"));
  EXPECT_EQ(load_model(g.path()).target.std, 4e-4);
}

TEST(ModelFile, RecordsItsPhysicsAndTheQuarterCar) {
  // The paper's two models keep their version-1 lines (physics: on / off); a quarter-car model
  // writes physics: qcar and its vehicle, which come back exactly.
  Model m = random_model();
  m.physics = Physics::second_derivative;
  EXPECT_NE(serialize_model(m).find("\nphysics: on\n"), std::string::npos);
  m.physics = Physics::none;
  EXPECT_NE(serialize_model(m).find("\nphysics: off\n"), std::string::npos);
  m.physics = Physics::qcar;
  m.vehicle = qcar::example();
  m.vehicle.c = 1234.5678;
  const std::string text = serialize_model(m);
  EXPECT_NE(text.find("\nphysics: qcar\nvehicle: m_s=" + format_number(m.vehicle.m_s) + " m_us=" +
                      format_number(m.vehicle.m_us) + " k_s=" + format_number(m.vehicle.k_s) +
                      " c=1234.5678 k_us=" + format_number(m.vehicle.k_us) + "\n"),
            std::string::npos)
      << text.substr(0, text.find("\n\n"));
  TempFile f(text);
  const Model back = load_model(f.path());
  EXPECT_EQ(back.physics, Physics::qcar);
  EXPECT_EQ(back.vehicle.c, 1234.5678);
  EXPECT_EQ(back.vehicle.k_us, m.vehicle.k_us);
  EXPECT_EQ(serialize_model(back), text);
  expect_model_error(reseal(text, "vehicle: ", "vehicle: m_s=1 m_us=2 k_s=3 c=4"), "bad 'vehicle'");
  expect_model_error(reseal(text, "vehicle: ", "vehicle: m_s=1 m_us=2 k_s=3 c=-4 k_us=5"),
                     "bad 'vehicle'");
  expect_model_error(reseal(text, "vehicle: ", "vehicle: m_us=2 m_s=1 k_s=3 c=4 k_us=5"),
                     "bad 'vehicle'");
  expect_model_error(reseal(text, "physics: ", "physics: on"), "'vehicle' goes with");
  expect_model_error(reseal(text, "physics: ", "physics: maybe"), "bad 'physics'");
  EXPECT_EQ(parse_physics("second-derivative"), Physics::second_derivative);
  EXPECT_THROW(parse_physics("on"), std::invalid_argument);
}

TEST(ModelFile, HeaderLinesAreNamedAndKnownKeysAppearOnce) {
  Model m = random_model();
  m.info.emplace_back("note", "a");
  m.info.emplace_back("note", "b");  // information keys may repeat, in order
  const std::string good = serialize_model(m);
  TempFile f(good);
  const Model back = load_model(f.path());
  ASSERT_EQ(back.info.size(), 3u);
  EXPECT_EQ(back.info[2], (std::pair<std::string, std::string>{"note", "b"}));
  EXPECT_EQ(serialize_model(back), good);
  // Line 4 (after the magic, format and rate) becomes `to`.
  auto line_4 = [&](const std::string& to) {
    const std::size_t at = good.find("activation: ");
    return good.substr(0, at) + to + good.substr(good.find('\n', at));
  };
  expect_model_error(line_4("rate: 2667"),
                     "damaged model header: line 4: key 'rate' repeated (first on line 3)");
  expect_model_error(line_4("activation=tanh"),
                     "line 4: expected 'key: value', got 'activation=tanh'");
}

TEST(ModelFile, ALinearPathThatWouldOverflowIsBlamedOnTheModel) {
  Model m = random_linear_model();
  // Each tap finite, their sum past sqrt(FLT_MAX) = 1.8e19: rtw-cnn's float sums would overflow.
  LinearPath<float> p = m.decoder.linear();
  p.g.setConstant(3e18f);
  m.decoder.set_linear(p);
  expect_model_error(serialize_model(m),
                     "the decoder's linear path has a gain (sum of |taps|) of 2.7");
  p.g.setConstant(1e18f);  // 9e18: within the bound
  m.decoder.set_linear(p);
  TempFile f(serialize_model(m));
  EXPECT_NO_THROW(load_model(f.path()));
}

// --- streaming inference ---

std::vector<double> signal(Eigen::Index n, double scale, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> f(2, 300), ph(0, 2 * std::numbers::pi);
  std::vector<double> s(n, 0.0);
  for (int k = 0; k < 8; ++k) {
    const double fk = f(rng), pk = ph(rng);
    for (Eigen::Index t = 0; t < n; ++t)
      s[t] += scale * std::sin(2 * std::numbers::pi * fk * t / 2667 + pk);
  }
  return s;
}

Frames run_stream(const Model& m, const Frames& in, RunOptions o, Eigen::Index block) {
  Header h = Header::make(static_cast<int>(in.cols()), Domain::time, 2667);
  h.set_channels({"x", "aba_right", "profile_right"}, {"-", "m/s^2", "m"});
  Runner r(m, h, o);
  Frames out(0, r.header().channels());
  auto append = [&](const Frames& f) {
    Frames j(out.rows() + f.rows(), out.cols());
    j << out, f;
    out.swap(j);
  };
  for (Eigen::Index s = 0; s < in.rows(); s += block)
    append(r.push(in.middleRows(s, std::min(block, in.rows() - s))));
  append(r.finish());
  return out;
}

// tol: of the output's scale (float rounding; a long path's FFT over a chunk rounds
// differently from the one over the whole signal).
void expect_blockwise_equals_whole_signal(const Model& m, double tol);

TEST(Runner, BlockwiseEqualsWholeSignal) {
  expect_blockwise_equals_whole_signal(random_model(), 1e-6);
}

TEST(Runner, BlockwiseEqualsWholeSignalWithLinearPaths) {
  expect_blockwise_equals_whole_signal(random_linear_model(), 1e-4);
}

// x extended by odd reflection about its end samples, pad each side (pad <= x.size() - 1).
Mat<float> odd_extended(const Mat<float>& x, Eigen::Index pad) {
  const Eigen::Index n = x.rows();
  Mat<float> e(n + 2 * pad, 1);
  for (Eigen::Index k = 1; k <= pad; ++k) {
    e(pad - k, 0) = 2 * x(0, 0) - x(k, 0);
    e(pad + n - 1 + k, 0) = 2 * x(n - 1, 0) - x(n - 1 - k, 0);
  }
  e.middleRows(pad, n) = x;
  return e;
}

void expect_blockwise_equals_whole_signal(const Model& m, double tol) {
  const Eigen::Index n = 5000;
  auto a = signal(n, 2.0, 1), u = signal(n, 3e-4, 2);
  Frames in(n, 3);
  for (Eigen::Index t = 0; t < n; ++t) in.row(t) << double(t), a[t], u[t];
  // Reference: each network over the whole signal at once, in the model's precision: the
  // encoder zero-padded ('same'), the decoder over its input odd-extended and cropped to the
  // record. One extension longer than the decoder's response extent serves all modes: beyond
  // the extent its length changes nothing.
  const Extent wide = response_extent(m, Mode::decode);
  const Eigen::Index P = std::max(wide.before, wide.after) + 7;
  Mat<float> xa(n, 1), xu(n, 1);
  for (Eigen::Index t = 0; t < n; ++t) {
    xa(t, 0) = static_cast<float>((a[t] - m.input.mean) / m.input.std);
    xu(t, 0) = static_cast<float>((u[t] - m.target.mean) / m.target.std);
  }
  const Mat<float> uh = m.encoder.forward(xa),
                   ad = m.decoder.forward(odd_extended(uh, P)).middleRows(P, n),
                   adu = m.decoder.forward(odd_extended(xu, P)).middleRows(P, n);
  for (Mode mode : {Mode::encode, Mode::decode, Mode::both})
    for (auto [chunk, block, threads] :
         {std::tuple{100, 77, 1}, {333, 1000, 2}, {100000, 5000, 1}}) {
      RunOptions o;
      o.mode = mode;
      o.chunk = chunk;
      o.threads = threads;
      o.trust_window = 0.01;  // 27 samples
      Frames out = run_stream(m, in, o, block);
      ASSERT_EQ(out.rows(), n);
      ASSERT_EQ(out.cols(), mode == Mode::both ? 8 : 4);
      EXPECT_EQ(out.leftCols(3), in);
      const double su = m.target.std, sa = m.input.std;
      double ssd = 0, ssp = 0;
      for (Eigen::Index t = 0; t < n; ++t) {
        if (mode == Mode::decode) {
          ASSERT_NEAR(out(t, 3), adu(t, 0) * sa + m.input.mean,
                      tol * sa * std::max(1.0f, std::abs(adu(t, 0))))
              << t;
          continue;
        }
        ASSERT_NEAR(out(t, 3), uh(t, 0) * su + m.target.mean, tol * su) << t;
        if (mode == Mode::encode) continue;
        ASSERT_NEAR(out(t, 4), ad(t, 0) * sa + m.input.mean,
                    tol * sa * std::max(1.0f, std::abs(ad(t, 0))))
            << t;
        // The physics ABA: at the first and last frame the neighbour's.
        const Eigen::Index c = std::clamp<Eigen::Index>(t, 1, n - 2);
        // The second difference of a long path's output carries its rounding times rate^2.
        const double d2_scale = m.encoder.has_linear()
                                    ? 2 * su * 2667 * 2667 * std::max(1.0f, std::abs(uh(c, 0)))
                                    : 0.0;
        const double d2 = (double(uh(c + 1, 0)) - 2.0 * uh(c, 0) + uh(c - 1, 0)) * su * 2667 * 2667;
        ASSERT_NEAR(out(t, 5), d2, tol * std::max({1.0, std::abs(d2), d2_scale})) << t;
        // Trust: trailing RMS over 27 samples (fewer at the start).
        const double ed = out(t, 4) - a[t], ep = out(t, 5) - a[t];
        ssd += ed * ed, ssp += ep * ep;
        if (t >= 27) {
          const double od = out(t - 27, 4) - a[t - 27], op = out(t - 27, 5) - a[t - 27];
          ssd -= od * od, ssp -= op * op;
        }
        const double w = double(std::min<Eigen::Index>(t + 1, 27));
        ASSERT_NEAR(out(t, 6), std::sqrt(std::max(0.0, ssd) / w), 1e-9 * (1 + out(t, 6))) << t;
        ASSERT_NEAR(out(t, 7), std::sqrt(std::max(0.0, ssp) / w), 1e-9 * (1 + out(t, 7))) << t;
      }
    }
}

TEST(Runner, AQuarterCarModelsPhysicsAbaIsTheVehiclesResponseToTheProfile) {
  // --both with a qcar model: aba_physics is the quarter car run over the whole profile output
  // from rest on its first sample (in metres, the ABA in m/s^2), block by block or at once.
  Model m = random_model();
  m.physics = Physics::qcar;
  m.vehicle = qcar::example();
  const Eigen::Index n = 4000;
  auto a = signal(n, 2.0, 1), u = signal(n, 3e-4, 2);
  Frames in(n, 3);
  for (Eigen::Index t = 0; t < n; ++t) in.row(t) << double(t), a[t], u[t];
  RunOptions o;
  o.mode = Mode::both;
  for (auto [chunk, block, threads] : {std::tuple{100, 77, 1}, {333, 1000, 2}}) {
    o.chunk = chunk;
    o.threads = threads;
    const Frames out = run_stream(m, in, o, block);
    const Eigen::VectorXd want = qcar::QuarterCarOperator(m.vehicle, 2667).apply(out.col(3));
    EXPECT_LT((out.col(5) - want).cwiseAbs().maxCoeff(), 1e-12 * want.cwiseAbs().maxCoeff());
    EXPECT_GT(want.cwiseAbs().maxCoeff(), 0);
  }
}

TEST(Runner, ResponseExtentIsTheStackOrTheLinearPath) {
  const Model m = random_model();  // encoder 6:5:1,6:5:3,1:3:1, decoder 5:3:1,1:5:2
  EXPECT_EQ(response_extent(m), (Extent{9, 9}));
  EXPECT_EQ(response_extent(m, Mode::decode), (Extent{5, 5}));
  EXPECT_EQ(response_extent(m, Mode::both), (Extent{14, 14}));
  Model l = random_linear_model();  // encoder path 1201:600, decoder path 9:4
  EXPECT_EQ(response_extent(l), (Extent{600, 600}));
  EXPECT_EQ(response_extent(l, Mode::both), (Extent{605, 605}));
  LinearPath<float> p;
  p.g = Vec<float>::Ones(41);
  p.lead = 30;  // 10 samples before, 30 after
  l.decoder.set_linear(p);
  EXPECT_EQ(response_extent(l, Mode::decode), (Extent{10, 30}));
  EXPECT_EQ(response_extent(l, Mode::both), (Extent{610, 630}));
  Model plain = Model::make(parse_arch("1:1:1"), parse_arch("1:1:1"), Activation::tanh);
  EXPECT_EQ(response_extent(plain, Mode::both), (Extent{1, 1}));  // the physics' neighbours
}

// The encoder's output is the plain ('same' zero-padded) network's everywhere, bit for bit (the
// ABA is not extended). The decoder's is beyond its response extent from either end: the
// extension only reaches the samples within it. And it is tight: the samples just inside the
// extent see the extension.
TEST(Runner, EncoderZeroPaddedDecoderExtensionChangesOnlyTheEnds) {
  const Model m = random_model();
  const Eigen::Index n = 3000;
  auto a = signal(n, 2.0, 3), u = signal(n, 3e-4, 4);
  for (Eigen::Index t = 0; t < n; ++t) a[t] += 1.5, u[t] += 2e-4;  // ends far from zero
  Frames in(n, 3);
  for (Eigen::Index t = 0; t < n; ++t) in.row(t) << double(t), a[t], u[t];
  Mat<float> xa(n, 1), xu(n, 1);
  for (Eigen::Index t = 0; t < n; ++t) {
    xa(t, 0) = static_cast<float>((a[t] - m.input.mean) / m.input.std);
    xu(t, 0) = static_cast<float>((u[t] - m.target.mean) / m.target.std);
  }
  const Mat<float> plain_u = m.encoder.forward(xa), plain_a = m.decoder.forward(xu);
  for (Mode mode : {Mode::encode, Mode::decode}) {
    RunOptions o;
    o.mode = mode;
    o.chunk = 100000;  // one chunk, as the plain forward
    const Frames out = run_stream(m, in, o, n);
    const Extent e = response_extent(m, mode);
    const Mat<float>& plain = mode == Mode::encode ? plain_u : plain_a;
    const Normalisation& ns = mode == Mode::encode ? m.target : m.input;
    auto value = [&](Eigen::Index t) {
      return static_cast<double>(plain(t, 0)) * ns.std + ns.mean;
    };
    if (mode == Mode::encode) {
      for (Eigen::Index t = 0; t < n; ++t) ASSERT_EQ(out(t, 3), value(t)) << t;
      continue;
    }
    for (Eigen::Index t = e.before; t < n - e.after; ++t) ASSERT_EQ(out(t, 3), value(t)) << t;
    EXPECT_NE(out(e.before - 1, 3), value(e.before - 1));
    EXPECT_NE(out(n - e.after, 3), value(n - e.after));
  }
}

// The reference for a linear-only network: y[i] = bias + sum_j g[j] xe[i + lead - j], xe zero
// outside the record or (odd) the odd extension of x about its end samples (for as far as the
// record reaches; zero beyond, where the record is shorter than the path).
std::vector<double> fir(const LinearPath<float>& p, const std::vector<double>& x, bool odd) {
  const auto n = static_cast<Eigen::Index>(x.size());
  auto xe = [&](Eigen::Index s) -> double {
    if (s >= 0 && s < n) return x[s];
    if (!odd) return 0.0;
    if (s < 0 && -s <= n - 1) return 2 * x[0] - x[-s];
    if (s >= n && s - (n - 1) <= n - 1) return 2 * x[n - 1] - x[2 * (n - 1) - s];
    return 0.0;
  };
  std::vector<double> y(x.size(), p.bias);
  for (Eigen::Index i = 0; i < n; ++i)
    for (int j = 0; j < p.taps(); ++j) y[i] += p.g(j) * xe(i + p.lead - j);
  return y;
}

// A network whose convolution stack is zero is its linear path alone: then its ends are the
// zero-padded (encoder) or odd-extended (decoder) FIR convolution, for short (direct) and long
// (FFT) paths, asymmetric leads, and a record shorter than the path.
TEST(Runner, LinearOnlyEndsAreTheFir) {
  std::mt19937_64 rng(11);
  for (auto [taps, lead, n] : {std::tuple{41, 10, 2000}, {301, 250, 2000}, {301, 40, 120}}) {
    Model m = Model::make(parse_arch("4:5:1,1:3:2"), parse_arch("3:3:1,1:3:1"), Activation::tanh);
    m.input_name = "aba_right";
    m.target_name = "profile_right";
    m.input = {0.2, 2.0};
    m.target = {1e-5, 3e-4};
    LinearPath<float> pe, pd;
    pe.g = (random_mat(taps, 1, rng) * 0.05).cast<float>();
    pe.lead = lead;
    pe.bias = 0.02f;
    pd.g = (random_mat(taps, 1, rng) * 0.05).cast<float>();
    pd.lead = taps - 1 - lead;
    m.encoder.set_linear(pe);
    m.decoder.set_linear(pd);
    auto a = signal(n, 2.0, 5), u = signal(n, 3e-4, 6);
    for (Eigen::Index t = 0; t < n; ++t) a[t] += 3.0, u[t] -= 4e-4;  // a step from zero at each end
    Frames in(n, 3);
    for (Eigen::Index t = 0; t < n; ++t) in.row(t) << double(t), a[t], u[t];
    for (Mode mode : {Mode::encode, Mode::decode}) {
      const bool enc = mode == Mode::encode;
      const Normalisation &ni = enc ? m.input : m.target, &no = enc ? m.target : m.input;
      std::vector<double> x(n);
      for (Eigen::Index t = 0; t < n; ++t) x[t] = ((enc ? a[t] : u[t]) - ni.mean) / ni.std;
      const std::vector<double> ref = fir(enc ? pe : pd, x, !enc);
      double scale = 0;
      for (double v : ref) scale = std::max(scale, std::abs(v));
      RunOptions o;
      o.mode = mode;
      o.chunk = 97;
      const Frames out = run_stream(m, in, o, 333);
      for (Eigen::Index t = 0; t < n; ++t)
        ASSERT_NEAR((out(t, 3) - no.mean) / no.std, ref[t], 2e-6 * scale)
            << "taps " << taps << " lead " << lead << " n " << n << " t " << t;
    }
  }
}

// The linear path's taps as an impulse response: tap j at lag j - lead (trust's convention:
// h[centre + k] weighs the input k samples before the output).
TEST(TrustExtent, LinearResponseAndExtentOfEachMode) {
  LinearPath<float> p;
  p.g = Vec<float>::Zero(41);
  p.lead = 30;  // 10 samples before, 30 after
  p.g(35) = 2;  // y[i] = 2 x[i - 5]
  Eigen::VectorXd h = linear_response(p);
  ASSERT_EQ(h.size(), 61);
  Eigen::VectorXd want = Eigen::VectorXd::Zero(61);
  want(30 + 5) = 2;
  EXPECT_EQ(h, want);
  // The stacks reach nowhere (1:1:1): the extent is the path's, one impulse 5 before.
  Model m = Model::make(parse_arch("1:1:1"), parse_arch("1:1:1"), Activation::tanh);
  m.decoder.set_linear(p);
  EXPECT_EQ(trust_extent(m, Mode::decode, 2667, 0).before, 5);
  EXPECT_EQ(trust_extent(m, Mode::decode, 2667, 0).after, 0);
  p.g.setZero();
  p.g(20) = -1;  // y[i] = -x[i + 10]: lag -10
  h = linear_response(p);
  want.setZero();
  want(30 - 10) = -1;
  EXPECT_EQ(h, want);
  m.decoder.set_linear(p);
  EXPECT_EQ(trust_extent(m, Mode::decode, 2667, 0).after, 10);
  // No path: the stack's receptive half (encoder 6:5:1,6:5:3,1:3:1: 2 + 6 + 1; decoder
  // 5:3:1,1:5:2: 1 + 4); --both's derived channel is the encoder's profile.
  const Model r = random_model();
  for (Mode mode : {Mode::encode, Mode::both}) {
    EXPECT_EQ(trust_extent(r, mode, 2667, 1).before, 9);
    EXPECT_EQ(trust_extent(r, mode, 2667, 1).after, 9);
  }
  EXPECT_EQ(trust_extent(r, Mode::decode, 2667, 1).before, 5);
  EXPECT_EQ(trust_extent(r, Mode::decode, 2667, 1).after, 5);
  // A long path: its band extent, far short of its full reach (600 each side), and no less than
  // the stack's.
  const Model l = random_linear_model();
  const trust::Extent band = trust::band_extent(l.encoder.linear().g.cast<double>(), 2667,
                                                1);  // lead 600 of 1201: h is g itself
  const trust::Extent e = trust_extent(l, Mode::encode, 2667, 1);
  EXPECT_EQ(e.before, std::max<Eigen::Index>(9, band.before));
  EXPECT_EQ(e.after, std::max<Eigen::Index>(9, band.after));
  EXPECT_LT(e.before + e.after, 1200);
}

// The CNN's stage with its trust companions: derived() in each mode, and profile_valid 0 exactly
// on the first `before` and last `after` samples of a clean input, 1 between.
TEST(TrustExtent, CnnStageMarksTheEnds) {
  for (const Model& m : {random_model(), random_linear_model()})
    for (Mode mode : {Mode::encode, Mode::decode, Mode::both}) {
      Header h = Header::make(3, Domain::time, 2667);
      h.set_channels({"x", "aba_right", "profile_right"}, {"-", "m/s^2", "m"});
      RunOptions o;
      o.mode = mode;
      o.chunk = 250;
      trust::TrustOptions t;
      auto stage = cnn_stage(m, o, t);
      const Header out = stage->header(h);
      const auto d = stage->derived();
      ASSERT_EQ(d.size(), 1u);
      EXPECT_EQ(d[0].input, mode == Mode::decode ? 2 : 1);
      EXPECT_EQ(d[0].output, 3);
      const std::string name = mode == Mode::decode ? "aba_decoder" : "profile";
      EXPECT_EQ(out.names()[3], name);
      const int valid = out.channels() - 1;
      EXPECT_EQ(out.names()[valid], name + "_valid");
      EXPECT_EQ(out.channels(), mode == Mode::both ? 9 : 5);

      const Eigen::Index n = 4000;
      auto a = signal(n, 2.0, 8), u = signal(n, 3e-4, 9);
      Frames in(n, 3);
      for (Eigen::Index i = 0; i < n; ++i) in.row(i) << double(i), a[i], u[i];
      Frames got(0, out.channels());
      auto append = [&](const Frames& f) {
        Frames j(got.rows() + f.rows(), got.cols());
        j << got, f;
        got.swap(j);
      };
      for (Eigen::Index s = 0; s < n; s += 700) {
        append(stage->push(in.middleRows(s, std::min<Eigen::Index>(700, n - s))));
        for (Frames f = stage->drain(); f.rows(); f = stage->drain()) append(f);
      }
      append(stage->finish());
      for (Frames f = stage->drain(); f.rows(); f = stage->drain()) append(f);
      ASSERT_EQ(got.rows(), n);
      const trust::Extent e = trust_extent(m, mode, 2667, t.validity.band_low);
      ASSERT_GT(e.before, 0);
      for (Eigen::Index i = 0; i < n; ++i)
        ASSERT_EQ(got(i, valid), i < e.before || i >= n - e.after ? 0.0 : 1.0)
            << i << " extent " << e.before << " " << e.after;
    }
}

TEST(Runner, ReplaceNamesAndRefusals) {
  const Model m = random_model();
  Header h = Header::make(2, Domain::time, 2667);
  h.set_channels({"aba_right", "profile"}, {"g", "m"});
  RunOptions o;
  EXPECT_THROW(Runner(m, h, o), DataError);  // 'profile' exists
  o.output.name = "u_hat";
  EXPECT_EQ(Runner(m, h, o).header().names(),
            (std::vector<std::string>{"aba_right", "profile", "u_hat"}));
  o.output.name = "";
  o.output.replace = true;
  EXPECT_THROW(Runner(m, h, o), DataError);  // replacing aba_right by a second 'profile'
  h.set_channels({"aba_right", "x"}, {"g", "m"});
  Runner replaced(m, h, o);
  EXPECT_EQ(replaced.header().names(), (std::vector<std::string>{"profile", "x"}));
  EXPECT_EQ(replaced.header().units(), (std::vector<std::string>{"m", "m"}));
  Header other = Header::make(1, Domain::time, 2000);
  try {
    Runner(m, other, RunOptions{.channel = "0"});
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("differs from the model's training rate 2667"),
              std::string::npos);
  }
  EXPECT_THROW(Runner(m, Header::make(1, Domain::time, 2667), RunOptions{}),
               DataError);  // no aba_right
}

// Golden vectors from NumPy (tools/dev/make_golden_nn.py): direct sums of the rtwm(5) definition.
class Golden : public ::testing::TestWithParam<std::string> {};

TEST_P(Golden, ForwardMatchesNumpy) {
  const std::string base = std::string(RTW_TEST_DATA) + "/nn_golden_" + GetParam();
  const Model m = load_model(base + ".rtwm");
  std::ifstream csv(base + ".csv");
  std::string line;
  std::getline(csv, line);
  ASSERT_EQ(line, "aba_right,profile,aba_decoder");
  std::vector<std::array<double, 3>> rows;
  while (std::getline(csv, line)) {
    std::array<double, 3> r{};
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf", &r[0], &r[1], &r[2]), 3);
    rows.push_back(r);
  }
  ASSERT_EQ(rows.size(), 600u);
  Frames in(600, 1);
  for (int t = 0; t < 600; ++t) in(t, 0) = rows[t][0];
  Header h = Header::make(1, Domain::time, 2667);
  h.set_channels({"aba_right"}, {"m/s^2"});
  RunOptions o;
  o.mode = Mode::both;
  o.chunk = 128;  // several chunks, so the overlap is exercised too
  Runner r(m, h, o);
  Frames a = r.push(in), b = r.finish(), out(600, 6);
  out << a, b;
  // The reference is NumPy's zero-padded networks: the encoder's profile everywhere, the
  // decoder's beyond its response extent from the ends (its input's odd extension reaches only
  // within it).
  const Extent e = response_extent(m, Mode::decode);
  for (int t = 0; t < 600; ++t) {
    // Normalised units, where float32 is good to about 1e-6.
    EXPECT_NEAR((out(t, 1) - rows[t][1]) / 0.003, 0, 1e-5) << t;
    if (t >= e.before && t < 600 - e.after) {
      EXPECT_NEAR((out(t, 2) - rows[t][2]) / 2, 0, 1e-5) << t;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Activations, Golden, ::testing::Values("tanh", "relu", "elu", "gelu"));

// --- training ---

// u: a band-limited random profile (40 sines of 30-250 Hz, amplitude ~ 1/f), a: its exact second
// derivative in time; both at 2667 Hz.
TrainingSet simulated(int recordings, double seconds, unsigned seed) {
  TrainingSet s;
  s.rate = 2667;
  s.input_unit = "m/s^2";
  s.target_unit = "m";
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> f(30, 250), ph(0, 2 * std::numbers::pi);
  for (int r = 0; r < recordings; ++r) {
    Recording rec;
    rec.source = "sim" + std::to_string(r);
    const auto n = static_cast<std::size_t>(seconds * 2667);
    rec.aba.assign(n, 0.0);
    rec.profile.assign(n, 0.0);
    for (int k = 0; k < 40; ++k) {
      const double fk = f(rng), pk = ph(rng), w = 2 * std::numbers::pi * fk, A = 1e-4 * 10 / fk;
      for (std::size_t t = 0; t < n; ++t) {
        const double x = w * t / 2667 + pk;
        rec.profile[t] += A * std::sin(x);
        rec.aba[t] += -A * w * w * std::sin(x);
      }
    }
    rec.target_end = static_cast<Eigen::Index>(n);
    s.recordings.push_back(std::move(rec));
  }
  return s;
}

TEST(Train, ReachesALowValidationLossAndIsDeterministic) {
  const TrainingSet tr = simulated(2, 4, 1), va = simulated(1, 2, 2);
  auto make = [] {
    Model m = Model::make(parse_arch("8:9:1,8:9:2,8:9:4,8:9:8,1:9:1"),
                          parse_arch("8:9:1,8:9:2,1:9:1"), Activation::tanh);
    m.lambda = 1, m.beta = 0.5;
    return m;
  };
  TrainOptions o;
  o.linear = "none";  // the paper's plain networks, from random weights
  o.window = 512;
  o.batch = 8;
  o.epochs = 30;
  o.patience = 0;
  o.lr = 3e-3;
  std::vector<EpochReport> reports;
  Model m = make();
  train(m, tr, va, o, [&](const EpochReport& r) { reports.push_back(r); });
  ASSERT_EQ(reports.size(), 30u);
  // Predicting the mean gives about 1 + 0.5 + 0.5 = 2 (normalised units).
  EXPECT_GT(reports.front().val.total, 0.5);
  double best = 1e9;
  for (const auto& r : reports) best = std::min(best, r.val.total);
  EXPECT_LT(best, 0.1);
  EXPECT_EQ(evaluate(m, va, 512, 1).total, best);  // the best model is the one kept
  // Same seed: the same model bit for bit, on 1 or 2 threads.
  Model m2 = make();
  o.threads = 2;
  train(m2, tr, va, o, nullptr);
  EXPECT_EQ(serialize_model(m2), serialize_model(m));
  Model m3 = make();
  o.seed = 2;
  train(m3, tr, va, o, nullptr);
  EXPECT_NE(serialize_model(m3), serialize_model(m));
}

TEST(Train, RefusesTooLittleData) {
  const TrainingSet tr = simulated(1, 0.1, 1);  // 266 frames
  Model m = Model::make(parse_arch("1:3:1"), parse_arch("1:3:1"), Activation::tanh);
  TrainOptions o;
  o.window = 512;
  try {
    train(m, tr, tr, o, nullptr);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(e.source(), "sim0");
    EXPECT_NE(std::string(e.what()).find("less than one window of 512"), std::string::npos);
  }
}

}  // namespace
}  // namespace rtw::nn
