// rtw-roughness in bounded memory (roughness_stream): the stream read block by block gives the
// sections and levels of the profile mapped whole (roughness_spectrum of track_profile) bit for
// bit, on journeys much longer than the stretch it holds.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rtw/condition/roughness.hpp"
#include "rtw/error.hpp"
#include "test_util.hpp"

namespace rtw::condition {
namespace {

// A rough profile: sines of 3 mm to 40 cm wavelength (amplitude about 1 um per band) and noise.
double profile_at(double x) {
  double z = 0;
  for (int b = 0; b < 22; ++b) {
    const double wavelength = std::pow(10.0, -(4.0 + b) / 10.0);
    z += 1e-6 * std::sin(2 * M_PI * x / wavelength + b);
  }
  return z;
}

// A time-domain journey of `length` m at about 6 m/s (a slow fluctuation, dips to a crawl below
// the minimum speed, and a roll back of 14 cm every 6 s), forwards or backwards, 2000 Hz.
Signal journey(double length, bool backwards, bool with_speed) {
  const double rate = 2000;
  std::vector<double> xs, vs;
  double x = 0, t = 0;
  while (x < length) {
    const double v = 6 + 5.5 * std::sin(2 * M_PI * t / 11) -
                     (std::fmod(t, 6.0) < 0.01 ? 20 : 0);  // the roll back
    x += v / rate, t += 1 / rate;
    xs.push_back(x), vs.push_back(v);
  }
  const auto n = static_cast<Eigen::Index>(xs.size());
  Signal s{Header::make(with_speed ? 3 : 2, Domain::time, rate), Frames(n, with_speed ? 3 : 2)};
  if (with_speed)
    s.header.set_channels({"profile", "position", "speed"}, {"m", "m", "m/s"});
  else
    s.header.set_channels({"profile", "position"}, {"m", "m"});
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1e-7);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double p =
        backwards ? 1000 - xs[static_cast<std::size_t>(i)] : 300 + xs[static_cast<std::size_t>(i)];
    s.frames(i, 0) = profile_at(p) + g(rng);
    s.frames(i, 1) = p;
    if (with_speed)
      s.frames(i, 2) =
          backwards ? -vs[static_cast<std::size_t>(i)] : vs[static_cast<std::size_t>(i)];
  }
  s.header.set("align_shift", "0.125");
  return s;
}

void expect_same(const RoughnessSpectrum& a, const RoughnessSpectrum& b, const std::string& what) {
  ASSERT_EQ(a.sections.size(), b.sections.size()) << what;
  for (std::size_t k = 0; k < a.sections.size(); ++k) {
    EXPECT_EQ(a.sections[k].start, b.sections[k].start) << what << " " << k;
    for (Eigen::Index i = 0; i < a.sections[k].level.size(); ++i) {
      const double u = a.sections[k].level[i], v = b.sections[k].level[i];
      EXPECT_TRUE(u == v || (std::isnan(u) && std::isnan(v)))
          << what << " " << k << " " << i << " " << u << " " << v;
    }
  }
  for (Eigen::Index i = 0; i < a.all.size(); ++i)
    EXPECT_TRUE(a.all[i] == b.all[i] || (std::isnan(a.all[i]) && std::isnan(b.all[i]))) << what;
  EXPECT_EQ(roughness_csv(a), roughness_csv(b)) << what;
}

RoughnessSpectrum streamed(const Signal& s, const TrackOptions& t, const RoughnessOptions& o) {
  test::TempFile file;
  test::write_stream(file.path(), s.header, s.frames);
  Input in(file.path());
  StreamReader reader(in);
  return roughness_stream(reader, "profile", t, o);
}

TEST(RoughnessStream, TimeDomainJourneysAsTheWholeRoute) {
  const TrackOptions t{.spacing = 0.001};
  for (bool backwards : {false, true})
    for (bool with_speed : {false, true}) {
      const Signal s = journey(330, backwards, with_speed);
      const RoughnessOptions o;
      const auto whole = roughness_spectrum(track_profile(s, "profile", t), o);
      const auto stream = streamed(s, t, o);
      EXPECT_GE(whole.sections.size(), 15u);
      expect_same(stream, whole,
                  std::string(backwards ? "backwards" : "forwards") +
                      (with_speed ? " speed" : " no speed"));
    }
}

TEST(RoughnessStream, SpaceDomainProfileAsTheWholeRoute) {
  const double rate = 1000;
  const auto n = static_cast<Eigen::Index>(250 * rate);
  Signal s{Header::make(1, Domain::space, rate), Frames(n, 1)};
  s.header.set_start(12.3456);
  s.header.set_channels({"profile"}, {"m"});
  for (Eigen::Index i = 0; i < n; ++i)
    s.frames(i, 0) = profile_at(12.3456 + static_cast<double>(i) / rate);
  for (double section : {20.0, 7.5}) {
    const RoughnessOptions o{.section = section};
    const auto whole = roughness_spectrum(track_profile(s, "profile", {}), o);
    expect_same(streamed(s, {}, o), whole, "space " + std::to_string(section));
  }
}

TEST(RoughnessStream, NoWholeSectionIsTheSameError) {
  const Signal s = journey(15, false, true);
  try {
    streamed(s, {.spacing = 0.001}, {});
    ADD_FAILURE() << "accepted";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("covers no whole section of 20 m"), std::string::npos)
        << e.what();
  }
}

// A profile with a validity companion: a section holding an invalid sample is left out (not a
// column, not in `all`), the others bit for bit as without the companion.
Signal with_validity(const Signal& s, double lo, double hi, int position_column) {
  Signal v{s.header, Frames(s.frames.rows(), s.frames.cols() + 1)};
  v.frames.leftCols(s.frames.cols()) = s.frames;
  v.header.add_channel("profile_valid", "-");
  for (Eigen::Index i = 0; i < s.frames.rows(); ++i) {
    const double x = position_column >= 0
                         ? s.frames(i, position_column)
                         : s.header.start() + static_cast<double>(i) / s.header.rate();
    v.frames(i, s.frames.cols()) = x >= lo && x <= hi ? 0.0 : 1.0;
  }
  return v;
}

void expect_without(const RoughnessSpectrum& got, const RoughnessSpectrum& all, double start,
                    const std::string& what) {
  ASSERT_EQ(got.sections.size() + 1, all.sections.size()) << what;
  EXPECT_EQ(got.left_out, 1) << what;
  for (std::size_t k = 0, g = 0; k < all.sections.size(); ++k) {
    if (all.sections[k].start == start) continue;
    ASSERT_EQ(got.sections[g].start, all.sections[k].start) << what;
    for (Eigen::Index b = 0; b < got.sections[g].level.size(); ++b) {
      const double u = got.sections[g].level[b], v = all.sections[k].level[b];
      EXPECT_TRUE(u == v || (std::isnan(u) && std::isnan(v))) << what << " " << k << " " << b;
    }
    ++g;
  }
  // `all`: the energy mean of the sections kept, by its formula.
  for (Eigen::Index b = 0; b < got.all.size(); ++b) {
    double sum = 0;
    int n = 0;
    for (const auto& sec : got.sections)
      if (std::isfinite(sec.level[b])) sum += std::pow(10.0, sec.level[b] / 10), ++n;
    if (n > 0) {
      EXPECT_NEAR(got.all[b], 10 * std::log10(sum / n), 1e-9) << what << " " << b;
    }
  }
}

TEST(RoughnessStream, SectionsHoldingAnInvalidSampleAreLeftOut) {
  const TrackOptions t{.spacing = 0.001};
  const RoughnessOptions o;
  {  // the time domain: invalid frames over 405-406 m of track, inside the section from 400
    const Signal s = journey(330, false, true);
    const auto plain = streamed(s, t, o);
    const Signal v = with_validity(s, 405, 406, 1);
    expect_without(streamed(v, t, o), plain, 400, "time");
    // and a few invalid frames only (1 cm of track)
    const Signal one = with_validity(s, 455.0, 455.01, 1);
    ASSERT_LT(one.frames.col(3).sum(), static_cast<double>(s.frames.rows()));
    expect_without(streamed(one, t, o), plain, 440, "time, 1 cm");
  }
  {  // the space domain: one invalid sample at 52.3456 m, in the section from 40
    const double rate = 1000;
    const auto n = static_cast<Eigen::Index>(250 * rate);
    Signal s{Header::make(1, Domain::space, rate), Frames(n, 1)};
    s.header.set_start(12.3456);
    s.header.set_channels({"profile"}, {"m"});
    for (Eigen::Index i = 0; i < n; ++i)
      s.frames(i, 0) = profile_at(12.3456 + static_cast<double>(i) / rate);
    const auto plain = streamed(s, {}, o);
    expect_without(streamed(with_validity(s, 52.3455, 52.3457, -1), {}, o), plain, 40, "space");
    // Every section invalid: an error naming the companion.
    try {
      streamed(with_validity(s, 0, 1e9, -1), {}, o);
      ADD_FAILURE() << "accepted";
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("marks invalid"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace rtw::condition
