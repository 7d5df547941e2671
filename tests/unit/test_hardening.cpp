// Hardening: every input bounded, no silent non-finite output, no leftovers, one clean line.
// Each test here failed before the hardening.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <limits>
#include <random>

#include "rtw/cli/cli.hpp"
#include "rtw/convert/csv.hpp"
#include "rtw/dsp/domain.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/error.hpp"
#include "rtw/nn/model.hpp"
#include "rtw/qcar/qcar.hpp"
#include "rtw/stats/stats.hpp"
#include "test_util.hpp"

namespace rtw {
namespace {

using test::error_of;
using test::TempFile;

TEST(Hardening, WriterRefusesANonFiniteResultNamingChannelAndSample) {
  Header h = Header::make(2, Domain::time, 100);
  h.set_channels({"a", "b"}, {"-", "-"});
  TempFile file;
  Output out(file.path());
  StreamWriter w(out, h);
  Frames f = Frames::Zero(4, 2);
  w.write(f);
  f(2, 1) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(error_of([&] { w.write(f); }),
            "output channel b sample 6 would be infinite: the computation overflowed (the "
            "input's values are too large for it)");
}

TEST(Hardening, WriterRefusesAFiniteValueBeyondF32AlwaysAndNaNOnlyByDefault) {
  Header h = Header::make(1, Domain::time, 100, SampleFormat::f32);
  TempFile file;
  Output out(file.path());
  StreamWriter w(out, h, {.allow_nonfinite = true});
  Frames f(2, 1);
  f << std::nan(""), 3e38;
  w.write(f);  // NaN passes when allowed; 3e38 fits
  f << 0, 1e300;
  EXPECT_NE(error_of([&] { w.write(f); }).find("sample 3 is 1e+300, beyond the f32 range"),
            std::string::npos);
}

TEST(Hardening, AnOutputHeaderOverTheLimitIsReportedAsSuch) {
  Header h = Header::make(1, Domain::time, 100);
  h.set("note", std::string(kMaxHeaderBytes - 100, 'x'));
  h.add_history(std::string(200, 'y'));
  TempFile file;
  Output out(file.path());
  const std::string e = error_of([&] { StreamWriter w(out, h); });
  EXPECT_NE(e.find("the output header would be"), std::string::npos) << e;
  EXPECT_NE(e.find("more than the 64 KiB"), std::string::npos) << e;
}

TEST(Hardening, StatisticsOfFiniteDataNearTheDoubleRangeAreFinite) {
  ChannelStats s;
  ComparisonAccumulator c;
  for (int i = 0; i < 100; ++i) {
    const double v = i % 2 ? 1e308 : -1e308;
    s.add(v);
    c.add(v, i % 3 ? v : 0.0);
  }
  EXPECT_LT(std::abs(s.mean()), 1e308 * 1e-15);
  EXPECT_DOUBLE_EQ(s.rms(), 1e308);  // exact: every |v| is 1e308
  const Comparison r = c.result();
  for (double v : {r.rmse, r.mae, r.max_abs_error, r.correlation, r.rms_a, r.rms_b})
    EXPECT_TRUE(std::isfinite(v)) << v;
  EXPECT_DOUBLE_EQ(r.max_abs_error, 1e308);
}

TEST(Hardening, RatesMustBeNormalAndInTheDocumentedRange) {
  EXPECT_FALSE(valid_rate(5e-324));
  EXPECT_FALSE(valid_rate(0));
  EXPECT_FALSE(valid_rate(-1));
  EXPECT_FALSE(valid_rate(2e9));
  EXPECT_TRUE(valid_rate(kMinRate));
  EXPECT_TRUE(valid_rate(20625));
  EXPECT_NE(error_of([] {
              Header::parse("channels: 1\nformat: f64\ndomain: time\nrate: 5e-324");
            }).find("'rate' must be a number from 1e-06 to 1e+09"),
            std::string::npos);
  EXPECT_NE(error_of([] { cli::to_rate("--rate", "0"); }).find("--rate must be a rate"),
            std::string::npos);
}

TEST(Hardening, CsvQuotingFollowsRfc4180OnInput) {
  TempFile in("\"a,x\",\"b \"\"q\"\"\"\n\"1.5\",  \"2\" \n\"3\",4\n");
  Input input(in.path());
  CsvReader r(input);
  EXPECT_EQ(r.columns(), (std::vector<std::string>{"a,x", "b \"q\""}));
  std::vector<double> row;
  ASSERT_TRUE(r.next(row));
  EXPECT_EQ(row, (std::vector<double>{1.5, 2}));
  ASSERT_TRUE(r.next(row));
  EXPECT_EQ(row, (std::vector<double>{3, 4}));
  EXPECT_FALSE(r.next(row));
}

TEST(Hardening, CsvQuotedNewlinesContinueTheRecord) {
  TempFile in("\"first\nname\",b\n1,2\n");
  Input input(in.path());
  CsvReader r(input);
  EXPECT_EQ(r.columns()[0], "first\nname");
  std::vector<double> row;
  ASSERT_TRUE(r.next(row));
  EXPECT_EQ(r.line(), 3u);
}

TEST(Hardening, CsvRefusesAnOverflowingNumberAndAnUnclosedQuote) {
  TempFile big("a\n1e400\n"), open("a\n\"1\n");
  Input i1(big.path()), i2(open.path());
  CsvReader r1(i1), r2(i2);
  std::vector<double> row;
  EXPECT_NE(error_of([&] { r1.next(row); }).find("'1e400' is beyond the range of a double"),
            std::string::npos);
  EXPECT_NE(error_of([&] { r2.next(row); }).find("no closing quote"), std::string::npos);
}

TEST(Hardening, CsvOutputQuotesFieldsThatNeedIt) {
  const std::vector<std::string> f = {"plain", "a,b", "say \"hi\"", " pad"};
  EXPECT_EQ(csv_line(f), "plain,\"a,b\",\"say \"\"hi\"\"\",\" pad\"\n");
}

TEST(Hardening, MessagesEscapeControlCharactersAndKeepTextAfterNul) {
  EXPECT_EQ(cli::printable("a\x1b[31mb\nc\td\x7f"), "a\\x1b[31mb\\nc\\td\\x7f");
  const DataError e(std::string("x\0y", 3), std::string("bad \0 value", 11));
  EXPECT_STREQ(e.what(), "bad \\x00 value");
  EXPECT_EQ(e.source(), "x\\x00y");
}

TEST(Hardening, FilterLimitsAreCheckedBeforeAllocation) {
  const dsp::Sos sos = dsp::design_butterworth(2, dsp::BandType::lowpass, {10}, 1000);
  dsp::ZeroPhaseFilter::Options o;
  o.pad.padlen = static_cast<int>(dsp::kMaxFilterSpan) + 1;
  EXPECT_THROW(dsp::ZeroPhaseFilter(sos, 1, o), UsageError);
  const dsp::Sos slow = dsp::design_butterworth(2, dsp::BandType::highpass, {1e-9}, 1000);
  EXPECT_NE(error_of([&] { dsp::ZeroPhaseFilter f(slow, 1); }).find("cut-off is too low"),
            std::string::npos);
  // A pad of 2^24 on a short signal: refused as too short; the pad is never allocated.
  o.pad.padlen = static_cast<int>(dsp::kMaxFilterSpan);
  dsp::ZeroPhaseFilter f(sos, 4096, o);
  f.push(Eigen::MatrixXd::Zero(3, 4096));
  EXPECT_NE(error_of([&] { f.finish(); }).find("needs more than the pad length 16777216"),
            std::string::npos);
}

TEST(Hardening, ModelHeaderIsCheckedAgainstTheFileBeforeLayersAreAllocated) {
  // A header naming a 4096-channel network (67 M weights, 270 MB) on a file of 1 KB.
  nn::Model m =
      nn::Model::make(nn::parse_arch("2:3:1,1:3:1"), nn::parse_arch("1:3:1"), nn::Activation::tanh);
  m.input_name = "aba", m.input_unit = "m/s^2", m.target_name = "profile", m.target_unit = "m";
  m.rate = 100, m.input = {0, 1}, m.target = {0, 1};
  std::string bytes = nn::serialize_model(m);
  const std::string small = "encoder: 2:3:1,1:3:1\n";
  const auto at = bytes.find(small);
  ASSERT_NE(at, std::string::npos);
  bytes.replace(at, small.size(), "encoder: 4096:4095:1,4096:4095:1,1:1:1\n");
  const std::string e = error_of([&] { nn::parse_model(bytes, "m.rtwm"); });
  EXPECT_TRUE(e.find("parameters:") != std::string::npos ||
              e.find("truncated model file") != std::string::npos)
      << e;
}

TEST(Hardening, CvodeFailureIsOneDataErrorAndSundialsPrintsNothing) {
  qcar::QuarterCarParams p = qcar::example();
  p.k_us = 1e300;
  Eigen::VectorXd u = Eigen::VectorXd::LinSpaced(200, 0, 1e-3);
  testing::internal::CaptureStderr();
  testing::internal::CaptureStdout();
  const std::string e = error_of([&] { qcar::simulate(p, u, 1000); });
  const std::string err = testing::internal::GetCapturedStderr();
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_NE(e.find("CVODE"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  EXPECT_EQ(err, "");
  EXPECT_EQ(out, "");
}

TEST(Hardening, FitOnNoiseWarnsNoBetterThanZero) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 1);
  Eigen::VectorXd u(3000), a(3000);
  for (Eigen::Index i = 0; i < u.size(); ++i) u(i) = 1e-3 * g(rng), a(i) = g(rng);
  qcar::FitOptions o;
  o.global_evals = 150;
  o.max_iterations = 30;
  const qcar::FitResult r = qcar::fit(u, a, 1000, qcar::example(), o);
  EXPECT_NEAR(r.zero_rmse, std::sqrt(a.squaredNorm() / 3000), 1e-12);
  ASSERT_FALSE(r.warnings.empty());
  bool no_better = false;
  for (const auto& w : r.warnings)
    no_better |= w.find("no better than predicting zero") != std::string::npos;
  EXPECT_EQ(r.rmse >= r.zero_rmse, no_better) << r.report();
  EXPECT_NE(r.report().find("predicting zero: RMSE"), std::string::npos);
}

// A signal during a run removes the temporary output file and ends the program by that signal.
TEST(Hardening, SignalsRemoveTheTemporaryOutput) {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    const std::string dir = std::filesystem::temp_directory_path() /
                            ("rtw_sig_" + std::to_string(::getpid()) + "_" + std::to_string(sig));
    std::filesystem::create_directory(dir);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      Output out(dir + "/out.rtw");
      out.write(std::string(1 << 21, 'x'));  // past the buffer: the temp file has data
      ::raise(sig);
      ::_exit(0);  // not reached
    }
    int status = 0;
    ::waitpid(child, &status, 0);
    EXPECT_TRUE(WIFSIGNALED(status)) << status;
    if (WIFSIGNALED(status)) {
      EXPECT_EQ(WTERMSIG(status), sig);
    }
    EXPECT_TRUE(std::filesystem::is_empty(dir)) << "signal " << sig << " left a file";
    std::filesystem::remove_all(dir);
  }
}

}  // namespace
}  // namespace rtw
