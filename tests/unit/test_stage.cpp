// The stage driver, the channel adapter and the output-channel policy (rtw/stage/stage.hpp),
// including HACKING.md's worked example, compiled here so that it stays true.
#include <gtest/gtest.h>

#include "rtw/error.hpp"
#include "rtw/stage/companions.hpp"
#include "rtw/stage/stage.hpp"
#include "test_util.hpp"

namespace {

using rtw::DataError;
using rtw::Domain;
using rtw::Frames;
using rtw::Header;
using rtw::UsageError;
namespace stage = rtw::stage;

// HACKING.md's worked example: the square of each chosen channel, nothing held back.
class Square : public stage::Kernel {
 public:
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override {
    return x.array().square().matrix();
  }
  Eigen::MatrixXd finish() override { return {}; }
};

// A kernel that holds back `lag` frames until the end, as a block filter does: its output
// frame i is input frame i times 10.
class Lagging : public stage::Kernel {
 public:
  explicit Lagging(Eigen::Index lag) : lag_(lag) {}
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override {
    held_.conservativeResize(held_.rows() + x.rows(), x.cols());
    held_.bottomRows(x.rows()) = x;
    const Eigen::Index ready = std::max<Eigen::Index>(0, held_.rows() - lag_);
    Eigen::MatrixXd out = 10 * held_.topRows(ready);
    Eigen::MatrixXd rest = held_.bottomRows(held_.rows() - ready);
    held_ = rest;
    return out;
  }
  Eigen::MatrixXd finish() override { return 10 * held_; }

 private:
  Eigen::Index lag_;
  Eigen::MatrixXd held_;
};

Header three_channels() {
  Header h = Header::make(3, Domain::time, 100);
  h.set_channels({"a", "position", "b"}, {"m/s^2", "m", "m/s^2"});
  return h;
}

// Runs a stage over frames pushed in blocks of `block`, returning the concatenated output.
Frames run_blocks(stage::Stage& s, const Frames& in, Eigen::Index block) {
  std::vector<Frames> parts;
  for (Eigen::Index i = 0; i < in.rows(); i += block)
    parts.push_back(s.push(in.middleRows(i, std::min(block, in.rows() - i))));
  parts.push_back(s.finish());
  Eigen::Index n = 0;
  for (const auto& p : parts) n += p.rows();
  Frames out(n, parts.back().cols());
  for (Eigen::Index at = 0; const auto& p : parts) {
    out.middleRows(at, p.rows()) = p;
    at += p.rows();
  }
  return out;
}

stage::ChannelStage::Spec lagging_spec(Eigen::Index lag) {
  stage::ChannelStage::Spec s;
  s.derive = [](const Header&, const stage::Channel& c) {
    return stage::Channel{c.name + "_x10", c.unit};
  };
  s.kernel = [lag](const Header&, const std::vector<int>&) {
    return std::make_unique<Lagging>(lag);
  };
  return s;
}

TEST(ChannelStage, PassThroughStaysAlignedWithALaggingKernel) {
  const Frames in = rtw::test::random_frames(1000, 3, 4);
  for (Eigen::Index lag : {0, 1, 37, 999, 5000})
    for (Eigen::Index block : {1, 7, 333, 1000}) {
      stage::ChannelStage s(lagging_spec(lag));
      const Header h = s.header(three_channels());
      ASSERT_EQ(h.names(), (std::vector<std::string>{"a", "position", "b", "a_x10", "b_x10"}));
      const Frames out = run_blocks(s, in, block);
      ASSERT_EQ(out.rows(), 1000);
      EXPECT_EQ(out.leftCols(3), in) << "lag " << lag << " block " << block;
      EXPECT_EQ(Eigen::MatrixXd(out.col(3)), Eigen::MatrixXd(10 * in.col(0)));
      EXPECT_EQ(Eigen::MatrixXd(out.col(4)), Eigen::MatrixXd(10 * in.col(2)));
    }
}

TEST(ChannelStage, ReplaceNameAndInPlace) {
  const Frames in = rtw::test::random_frames(50, 3, 5);
  auto spec = lagging_spec(3);
  spec.output.replace = true;
  stage::ChannelStage replaced(spec);
  EXPECT_EQ(replaced.header(three_channels()).names(),
            (std::vector<std::string>{"a_x10", "position", "b_x10"}));
  const Frames out = run_blocks(replaced, in, 8);
  EXPECT_EQ(Eigen::MatrixXd(out.col(1)), Eigen::MatrixXd(in.col(1)));
  EXPECT_EQ(Eigen::MatrixXd(out.col(2)), Eigen::MatrixXd(10 * in.col(2)));

  spec = lagging_spec(3);
  spec.channels = {"b"};
  spec.output.name = "est";
  stage::ChannelStage named(spec);
  EXPECT_EQ(named.header(three_channels()).names(),
            (std::vector<std::string>{"a", "position", "b", "est"}));

  spec.channels = {};
  stage::ChannelStage two(spec);  // --name with two channels chosen
  EXPECT_THROW(two.header(three_channels()), UsageError);

  spec = lagging_spec(0);
  spec.output.name = "position";
  spec.channels = {"a"};
  stage::ChannelStage clash_one(spec);
  EXPECT_THROW(clash_one.header(three_channels()), DataError);
}

TEST(ChannelStage, DefaultSelectionLeavesThePositionAlone) {
  Header h = three_channels();
  EXPECT_EQ(stage::select_channels(h, {}), (std::vector<int>{0, 2}));
  EXPECT_EQ(stage::select_channels(h, {"b", "0", "b"}), (std::vector<int>{0, 2}));
  EXPECT_THROW(stage::select_channels(h, {"nope"}), DataError);
  Header p = Header::make(1, Domain::time, 100);
  p.set_channels({"position"}, {"m"});
  EXPECT_THROW(stage::select_channels(p, {}), DataError);
  // ... and rtw-align's recorded position.
  Header aligned = Header::make(3, Domain::time, 100);
  aligned.set_channels({"aba", "position", "position_recorded"}, {"m/s^2", "m", "m"});
  EXPECT_EQ(stage::select_channels(aligned, {}), (std::vector<int>{0}));
}

TEST(ChannelStage, DefaultSelectionLeavesTheCompanionsAlone) {
  Header h = Header::make(5, Domain::time, 100);
  h.set_channels({"profile", "profile_valid", "profile_sd", "sd", "valid"},
                 {"m", "-", "m", "m", "-"});
  EXPECT_EQ(stage::select_channels(h, {}), (std::vector<int>{0, 3, 4}));
  EXPECT_EQ(stage::select_channels(h, {"profile_sd"}), (std::vector<int>{2}));
  EXPECT_EQ(stage::valid_column(h, 0), 1);
  EXPECT_EQ(stage::sd_column(h, 0), 2);
  EXPECT_FALSE(stage::valid_column(h, 3).has_value());
  EXPECT_FALSE(stage::sd_column(h, 7).has_value());
  EXPECT_TRUE(stage::is_valid(1.0));
  EXPECT_FALSE(stage::is_valid(0.5));
  EXPECT_FALSE(stage::is_valid(std::nan("")));
}

TEST(Stage, WorkedExampleOfHacking) {
  stage::ChannelStage::Spec s;
  s.channels = {"a"};
  s.derive = [](const Header&, const stage::Channel& c) {
    return stage::Channel{c.name + "_squared", "(" + c.unit + ")^2"};
  };
  s.kernel = [](const Header&, const std::vector<int>&) { return std::make_unique<Square>(); };
  stage::ChannelStage square(s);
  const Header h = square.header(three_channels());
  EXPECT_EQ(h.names().back(), "a_squared");
  EXPECT_EQ(h.units().back(), "(m/s^2)^2");
  const Frames in = rtw::test::random_frames(20, 3, 6);
  const Frames out = run_blocks(square, in, 6);
  EXPECT_EQ(Eigen::MatrixXd(out.col(3)), Eigen::MatrixXd(in.col(0).array().square().matrix()));
}

TEST(Driver, WritesHistoryAttributesErrorsAndLeavesNoOutput) {
  rtw::test::TempFile in_file, out_file, bad_out;
  const Frames in = rtw::test::random_frames(300, 3, 7);
  rtw::test::write_stream(in_file.path(), three_channels(), in);
  stage::ChannelStage s(lagging_spec(11));
  stage::run(s, {.input = in_file.path(), .output = out_file.path(), .history = "rtw-x --y"});
  const rtw::Signal got = rtw::read_signal(out_file.path());
  EXPECT_EQ(got.header.history().back(), "rtw-x --y");
  EXPECT_EQ(got.frames.rows(), 300);
  EXPECT_EQ(got.frames.leftCols(3), in);

  // A kernel's DataError without a source is given the input's name; no output is left.
  std::filesystem::remove(bad_out.path());
  stage::ChannelStage::Spec failing = lagging_spec(0);
  failing.kernel = [](const Header&, const std::vector<int>&) -> std::unique_ptr<stage::Kernel> {
    throw DataError("too short");
  };
  stage::ChannelStage f(failing);
  try {
    stage::run(f, {.input = in_file.path(), .output = bad_out.path(), .history = "h"});
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(e.source(), in_file.path());
    EXPECT_STREQ(e.what(), "too short");
  }
  EXPECT_FALSE(std::filesystem::exists(bad_out.path()));
}

TEST(Driver, WholeSignalStageWritesTheHeaderItLearnsFromTheData) {
  rtw::test::TempFile in_file, out_file;
  rtw::test::write_stream(in_file.path(), three_channels(), rtw::test::random_frames(40, 3, 8));
  // Keeps the second half and moves the start accordingly, as a trimming stage does.
  stage::WholeSignalStage half([](const Header& in) { return in; },
                               [](rtw::Signal s) {
                                 const Eigen::Index n = s.frames.rows() / 2;
                                 s.header.set_start(s.header.axis(n));
                                 Frames kept = s.frames.bottomRows(s.frames.rows() - n);
                                 return rtw::Signal{s.header, kept};
                               });
  stage::run(half, {.input = in_file.path(), .output = out_file.path(), .history = "h"});
  const rtw::Signal got = rtw::read_signal(out_file.path());
  EXPECT_EQ(got.frames.rows(), 20);
  EXPECT_DOUBLE_EQ(got.header.start(), 0.2);
}

TEST(Kernel, RunKernelConcatenates) {
  Lagging k(5);
  const Eigen::MatrixXd x = rtw::test::random_frames(23, 2, 9);
  EXPECT_EQ(stage::run_kernel(k, x, 4), Eigen::MatrixXd(10 * x));
}

}  // namespace
