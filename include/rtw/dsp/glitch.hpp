// Position glitches: samples of a position channel that no vehicle can have reached (a GNSS
// fix far off). The one place where they are defined, found and bridged. Two rules are in use,
// because the two programs see different data:
//
// - The speed rule (rtw-resample --max-speed V; SpaceMapper, BridgedPositions): a sample is a
//   glitch when its distance from the last good sample exceeds V times the time between them
//   plus a slack (--to-space: one grid spacing; --to-time: none). The reference before the first
//   good sample is the median of the first five samples, 5 / rate before sample 0, so that a
//   glitch at sample 0 is found too. It needs nothing but the position and the rate and decides
//   each sample as it arrives (after the first five), so it streams. SpeedGlitches.
// - The jump rule (rtw-align --max-jump J with the speed channel v, if there is one): a jump is a
//   step between neighbouring samples larger than J + |v| dt; near each jump, the samples
//   further than J / 2 from the median of the kJumpRun samples on each side are glitches. A jump
//   that remains after bridging is a step in the track's chainage, not a glitch. It looks at both
//   sides of a sample, so it needs the whole segment. jump_glitches.
//
// Either way a run of glitches is bridged by the straight line between the good samples around
// it, a run at the start takes the first good sample and a run at the end the last one
// (LineBridge).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace rtw::dsp {

// The speed rule, sample by sample. Samples are pushed in order; each is decided once: at once
// after the first five, which wait for their median (and at finish, if there are fewer).
class SpeedGlitches {
 public:
  static constexpr std::size_t kHead = 5;  // samples whose median is the first reference
  // Checks nothing unless rate > 0 and max_speed > 0 (every sample is good).
  SpeedGlitches(double rate, double max_speed, double slack);
  bool active() const { return active_; }
  // Samples pushed but not decided yet (the head waiting for its median).
  std::size_t waiting() const { return head_.size(); }
  // Pushes sample p; calls decided(index, position, glitch) for every sample decided now, in order.
  template <class F>
  void push(double p, F&& decided) {
    if (!active_) return decided(n_++, p, false);
    if (!head_done_) {
      head_.push_back(p);
      if (head_.size() == kHead) start(decided);
      return;
    }
    decided(n_, p, test(n_, p)), ++n_;
  }
  // The end: decides the samples still waiting.
  template <class F>
  void finish(F&& decided) {
    if (active_ && !head_done_ && !head_.empty()) start(decided);
  }
  Eigen::Index count() const { return count_; }
  // "N position samples jump faster than V m/s (--max-speed): sample I at P m, ..." (the first
  // five); empty without glitches.
  std::string describe() const;

 private:
  template <class F>
  void start(F& decided) {
    head_done_ = true;
    last_ = median(head_);
    const std::vector<double> head = std::move(head_);
    head_.clear();
    for (double h : head) decided(n_, h, test(n_, h)), ++n_;
  }
  static double median(std::vector<double> v);
  bool test(Eigen::Index i, double p);  // true: a glitch (recorded); false: the new reference

  double rate_, max_speed_, slack_;
  bool active_, head_done_ = false, have_last_ = false;
  std::vector<double> head_;
  double last_ = 0;
  Eigen::Index n_ = 0, last_i_ = 0, count_ = 0;
  std::vector<Eigen::Index> first_i_;
  std::vector<double> first_p_;
};

// A glitch bridge as a stream: positions in with their verdict, positions out with every glitch
// replaced (see the header comment). Output waits for the good sample after a run.
class LineBridge {
 public:
  void push(double p, bool glitch);
  // The end: a trailing run takes the last good sample. False if there were glitches but no
  // good sample (nothing comes out for them then).
  bool finish();
  std::vector<double>& ready() { return ready_; }  // the positions decided, in order

 private:
  bool have_last_ = false;
  double last_ = 0;
  std::size_t pending_ = 0;  // glitches since the last good sample
  std::vector<double> ready_;
};

// The jump rule (rtw-align) over a segment x, sampled every dt: its glitches found and bridged
// in place. speed may be null (no speed channel). The caller refuses a segment where more than
// one step in 20 is a jump (then nothing is bridged), where most samples are glitches (then x is
// left as it was), or where a jump remains (a step).
inline constexpr Eigen::Index kJumpRun = 32;  // samples on each side of the median
struct JumpGlitches {
  Eigen::Index jumps = 0;              // steps larger than the rule allows, before bridging
  std::vector<Eigen::Index> glitches;  // the samples bridged, increasing
  std::vector<double> was;             // their positions before
  Eigen::Index step = -1;              // the first sample of a jump that remains; -1: none
};
JumpGlitches bridge_jump_glitches(Eigen::VectorXd& x, const Eigen::VectorXd* speed, double dt,
                                  double max_jump);

}  // namespace rtw::dsp
