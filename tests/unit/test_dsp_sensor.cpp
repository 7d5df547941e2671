// The sensor's response H(f) against the exact magnitude and phase of first-order high-passes,
// and the rtw-sensor(5) reader's errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "rtw/dsp/integrate.hpp"
#include "rtw/dsp/sensor.hpp"
#include "rtw/error.hpp"

namespace {

using rtw::dsp::SensorResponse;

TEST(Sensor, ResponseIsTheProductOfFirstOrderHighPasses) {
  const SensorResponse s{.highpass = {0.318, 0.1}, .gain = 2.5};
  for (double f : {0.01, 0.1, 0.318, 1.0, 1.5, 10.0, 1000.0}) {
    // |s / (s + w)| = f / sqrt(f^2 + fk^2), arg = atan(fk / f): a lead.
    double mag = 2.5, phase = 0;
    for (double fk : s.highpass) mag *= f / std::hypot(f, fk), phase += std::atan(fk / f);
    const auto h = s.at(f);
    EXPECT_NEAR(std::abs(h), mag, 1e-14 * mag) << f;
    EXPECT_NEAR(std::arg(h), phase, 1e-14) << f;
  }
  // The figure: the IEPE chain leads by 23.4 degrees at 1 Hz.
  EXPECT_NEAR(std::arg(s.at(1.0)) * 180 / std::numbers::pi, 23.35, 0.01);
  // -3 dB at a single corner.
  EXPECT_NEAR(std::abs(SensorResponse{.highpass = {0.5}}.at(0.5)), std::sqrt(0.5), 1e-15);
  EXPECT_EQ(s.at(0), std::complex<double>(0));
  EXPECT_TRUE(SensorResponse{}.ideal());
  EXPECT_FALSE(s.ideal());
}

TEST(Sensor, ParsesAndFormatsRoundTrip) {
  const auto s = rtw::dsp::parse_sensor(
      "# a comment\n\nhighpass: 0.3183098861837907 0.1  # the two corners\ngain: 0.98\n", "x");
  ASSERT_EQ(s.highpass.size(), 2u);
  EXPECT_DOUBLE_EQ(s.highpass[0], 0.3183098861837907);
  EXPECT_DOUBLE_EQ(s.highpass[1], 0.1);
  EXPECT_DOUBLE_EQ(s.gain, 0.98);
  const auto back = rtw::dsp::parse_sensor(rtw::dsp::format_sensor(s), "y");
  EXPECT_EQ(back.highpass, s.highpass);
  EXPECT_EQ(back.gain, s.gain);
  EXPECT_TRUE(rtw::dsp::parse_sensor("", "empty").ideal());
  EXPECT_TRUE(rtw::dsp::parse_sensor(rtw::dsp::format_sensor({}), "z").ideal());
}

// The error's source and message for a text.
std::pair<std::string, std::string> error_of(const std::string& text) {
  try {
    rtw::dsp::parse_sensor(text, "chain.txt");
  } catch (const rtw::DataError& e) {
    return {e.source(), e.what()};
  }
  return {"", "no error"};
}

TEST(Sensor, ErrorsNameTheFileAndTheLine) {
  const std::pair<std::string, std::string> cases[] = {
      {"gain: 1\nhighpass: 0.1 -2\n", "line 2: highpass"},
      {"highpass: 0.1\n# c\nhighpass: 0.2\n", "line 3: key 'highpass' repeated"},
      {"highpass:\n", "line 1: highpass: at least one"},
      {"\ngain: 0\n", "line 2: gain"},
      {"gain: 1 2\n", "line 1: gain: one number"},
      {"gain: 1x\n", "line 1: gain"},
      {"highpass: nan\n", "line 1: highpass"},
      {"corner: 3\n", "line 1: unknown key 'corner'"},
      {"highpass 0.1\n", "line 1: expected"},
  };
  for (const auto& [text, want] : cases) {
    const auto [source, what] = error_of(text);
    EXPECT_EQ(source, "chain.txt") << text;
    EXPECT_NE(what.find(want), std::string::npos) << text << " -> " << what;
  }
  try {
    rtw::dsp::read_sensor("/nonexistent/sensor.txt");
    FAIL();
  } catch (const rtw::DataError& e) {
    EXPECT_EQ(e.source(), "/nonexistent/sensor.txt");
  }
}

// The spectral integrator with a sensor: its response times H(f) is the one without, and the
// deconvolution stays bounded below the corners (the drift high-pass falls faster than 1 / H
// grows).
TEST(Sensor, SpectralIntegratorDividesByTheResponse) {
  rtw::dsp::IntegrateOptions plain{.times = 2, .method = rtw::dsp::IntegrationMethod::spectral};
  rtw::dsp::IntegrateOptions with = plain;
  with.sensor = {.highpass = {0.318, 0.1}, .gain = 0.5};
  for (double f : {0.01, 0.1, 0.25, 1.0, 2.0, 100.0}) {
    const auto a = rtw::dsp::spectral_response(f, 0.25, with) * with.sensor.at(f);
    const auto b = rtw::dsp::spectral_response(f, 0.25, plain);
    EXPECT_NEAR(std::abs(a - b), 0, 1e-12 * std::abs(b)) << f;
  }
  // 1/H at 0.25 Hz: |1 + 0.318 / (j 0.25)| |1 + 0.1 / (j 0.25)| / 0.5.
  EXPECT_NEAR(std::abs(rtw::dsp::spectral_response(0.25, 0.25, with) /
                       rtw::dsp::spectral_response(0.25, 0.25, plain)),
              std::hypot(1, 0.318 / 0.25) * std::hypot(1, 0.1 / 0.25) / 0.5, 1e-12);
  EXPECT_EQ(rtw::dsp::spectral_response(0, 0.25, with), std::complex<double>(0));
  EXPECT_LT(std::abs(rtw::dsp::spectral_response(1e-3, 0.25, with)), 1e-6);
  // The trapezoid cannot divide by H(f).
  rtw::dsp::IntegrateOptions trap = with;
  trap.method = rtw::dsp::IntegrationMethod::trapezoid;
  EXPECT_THROW(rtw::dsp::integrate(Eigen::VectorXd::Zero(100), 100, rtw::Domain::time, trap),
               rtw::UsageError);
}

}  // namespace
