// The local power of a channel in bands (rtw/trust/trust.hpp, LocalPower): the SD models'
// features, streamed.
#include <algorithm>
#include <cmath>
#include <deque>

#include "rtw/dsp/filter.hpp"
#include "rtw/error.hpp"
#include "rtw/trust/trust.hpp"

namespace rtw::trust {

namespace {

// The mean of the samples within `half` of each sample (fewer at the ends), streamed: sample i
// comes out when sample i + half has gone in, or at finish.
class CentredMean {
 public:
  explicit CentredMean(Eigen::Index half) : half_(half) {}
  void push(double v, std::vector<double>& out) {
    window_.push_back(v);
    sum_ += v;
    ++in_;
    emit(out, false);
  }
  void finish(std::vector<double>& out) { emit(out, true); }

 private:
  // window_ holds samples [first_, in_); output next_ needs [next_ - half, next_ + half].
  void emit(std::vector<double>& out, bool final) {
    while (next_ < in_ && (final || next_ + half_ < in_)) {
      const Eigen::Index lo = std::max<Eigen::Index>(0, next_ - half_);
      while (first_ < lo) sum_ -= window_.front(), window_.pop_front(), ++first_;
      out.push_back(static_cast<double>(std::max<long double>(0, sum_)) /
                    static_cast<double>(window_.size()));
      ++next_;
    }
  }
  Eigen::Index half_, in_ = 0, first_ = 0, next_ = 0;
  std::deque<double> window_;
  long double sum_ = 0;  // of a few thousand positive powers: long double keeps it exact enough
};

}  // namespace

struct LocalPower::Impl {
  struct Band {
    std::unique_ptr<dsp::ZeroPhaseFilter> filter;  // null: the whole signal
    CentredMean mean;
    std::deque<double> ready;
  };
  std::vector<Band> bands;

  void take(Band& b, const Eigen::MatrixXd& y) {
    std::vector<double> out;
    for (Eigen::Index i = 0; i < y.rows(); ++i) b.mean.push(y(i, 0) * y(i, 0), out);
    b.ready.insert(b.ready.end(), out.begin(), out.end());
  }
  Eigen::MatrixXd pop() {
    std::size_t n = bands.empty() ? 0 : bands[0].ready.size();
    for (const auto& b : bands) n = std::min(n, b.ready.size());
    Eigen::MatrixXd p(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(bands.size()));
    for (std::size_t k = 0; k < bands.size(); ++k)
      for (std::size_t i = 0; i < n; ++i) {
        p(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = bands[k].ready.front();
        bands[k].ready.pop_front();
      }
    return p;
  }
};

LocalPower::LocalPower(double rate, double window,
                       const std::vector<std::pair<double, double>>& bands)
    : impl_(std::make_unique<Impl>()) {
  const auto half = std::max<Eigen::Index>(0, static_cast<Eigen::Index>(window * rate / 2));
  for (const auto& [low, high] : bands) {
    Impl::Band b{nullptr, CentredMean(half), {}};
    if (low > 0 || high > 0) {
      const bool high_ok = high > 0 && high < rate / 2;
      const dsp::Sos sos =
          low > 0 && high_ok
              ? dsp::design_butterworth(4, dsp::BandType::bandpass, {low, high}, rate)
          : low > 0 ? dsp::design_butterworth(4, dsp::BandType::highpass, {low}, rate)
                    : dsp::design_butterworth(4, dsp::BandType::lowpass, {high}, rate);
      dsp::ZeroPhaseFilter::Options o;
      o.threads = 1;
      // Blocks of 65536 samples overlapping by 16 periods of the band's lowest edge, not the
      // filter's settle length: at 2667 Hz a 1-2 Hz band would settle over blocks of minutes,
      // and every other band's power would wait for it (memory growing with the record). A
      // local power needs the filter's transient to 1e-6, not to the last bit.
      const double edge = low > 0 ? low : high;
      o.block = 65536;
      o.overlap =
          std::max<Eigen::Index>(64, static_cast<Eigen::Index>(std::ceil(16 * rate / edge)));
      b.filter = std::make_unique<dsp::ZeroPhaseFilter>(sos, 1, o);
    }
    impl_->bands.push_back(std::move(b));
  }
}

LocalPower::~LocalPower() = default;

Eigen::MatrixXd LocalPower::push(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  for (auto& b : impl_->bands) impl_->take(b, b.filter ? b.filter->push(x) : Eigen::MatrixXd(x));
  return impl_->pop();
}

Eigen::MatrixXd LocalPower::finish() {
  for (auto& b : impl_->bands) {
    if (b.filter) impl_->take(b, b.filter->finish());
    std::vector<double> out;
    b.mean.finish(out);
    b.ready.insert(b.ready.end(), out.begin(), out.end());
  }
  return impl_->pop();
}

}  // namespace rtw::trust
