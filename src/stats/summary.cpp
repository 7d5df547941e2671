// The summaries of rtw-info and rtw-compare (rtw/stats/summary.hpp).
#include "rtw/stats/summary.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/io/json.hpp"
#include "rtw/stage/companions.hpp"

namespace rtw {
namespace {

std::string num(double v) {
  return format_number(v);
}

// Frames to skip in a and in b so that both start at the same axis value.
std::pair<Eigen::Index, Eigen::Index> common_start(const Header& a, const Header& b,
                                                   const std::string& sa, const std::string& sb) {
  if (a.domain() != b.domain())
    throw DataError(sa + " and " + sb + ": domains differ (" + to_string(a.domain()) + " and " +
                    to_string(b.domain()) + ")");
  if (std::abs(a.rate() - b.rate()) > 1e-12 * a.rate())
    throw DataError(sa + " and " + sb + ": rates differ (" + num(a.rate()) + " and " +
                    num(b.rate()) + "); resample one with rtw-resample");
  const double offset = (b.start() - a.start()) * a.rate();  // in samples
  const double whole = std::round(offset);
  if (std::abs(offset - whole) > 1e-6)
    throw DataError(sa + " and " + sb + ": sample grids are offset by " + num(offset - whole) +
                    " of a sample; resample one onto the other's grid");
  const auto k = static_cast<Eigen::Index>(whole);
  return k >= 0 ? std::pair<Eigen::Index, Eigen::Index>{k, 0}
                : std::pair<Eigen::Index, Eigen::Index>{0, -k};
}

// A stream read for comparison: a non-finite sample refused with StreamReader's own message,
// except in a trust companion (an SD may be NaN where unknown, a NaN validity means not valid)
// and in a compared channel where its validity companion marks the sample invalid (an
// estimator may leave garbage there).
class ComparedReader {
 public:
  ComparedReader(StreamReader& r, const std::vector<int>& compared) : r_(r) {
    const Header& h = r.header();
    names_ = h.names();
    valid_of_.assign(names_.size(), -1);
    for (int c : compared)
      if (const auto v = stage::valid_column(h, c)) valid_of_[static_cast<std::size_t>(c)] = *v;
  }
  // The column of compared channel c's validity companion, or -1.
  int valid_of(int c) const { return valid_of_[static_cast<std::size_t>(c)]; }
  const std::string& source() const { return r_.source(); }
  Eigen::Index read(Frames& block, Eigen::Index max_frames) {
    const Eigen::Index first = r_.frames_read(), n = r_.read(block, max_frames);
    if (!block.topRows(n).allFinite()) check(block, n, first);
    return n;
  }
  void skip(Eigen::Index n) {
    Frames block;
    while (n > 0) {
      const Eigen::Index got = read(block, std::min(n, kBlockFrames));
      if (got == 0) return;
      n -= got;
    }
  }

 private:
  void check(const Frames& block, Eigen::Index n, Eigen::Index first) const {
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index c = 0; c < block.cols(); ++c) {
        const double v = block(i, c);
        if (std::isfinite(v) || stage::is_companion(names_[static_cast<std::size_t>(c)])) continue;
        const int vc = valid_of_[static_cast<std::size_t>(c)];
        if (vc >= 0 && !stage::is_valid(block(i, vc))) continue;
        throw DataError(r_.source(), "channel " + names_[static_cast<std::size_t>(c)] + " sample " +
                                         std::to_string(first + i) + " is " +
                                         (std::isnan(v) ? "NaN" : "infinite") +
                                         " (rtw-info counts non-finite values)");
      }
  }
  StreamReader& r_;
  std::vector<std::string> names_;
  std::vector<int> valid_of_;
};

}  // namespace

StreamSummary summarize(StreamReader& in) {
  StreamSummary s{in.source(), in.header(), 0, {}};
  s.channels.resize(static_cast<std::size_t>(in.header().channels()));
  Frames block;
  while (Eigen::Index n = in.read(block)) {
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index c = 0; c < block.cols(); ++c) s.channels[c].add(block(i, c));
    s.frames += n;
  }
  return s;
}

std::string summary_text(const StreamSummary& s) {
  std::ostringstream out;
  const Header& h = s.header;
  // Escaped: a header value (or a file name) must not send control sequences to a terminal.
  out << cli::printable(s.source) << ":\n";
  for (const auto& e : h.entries())
    out << "  " << cli::printable(e.key) << ": " << cli::printable(e.value) << "\n";
  const double extent = static_cast<double>(s.frames) / h.rate();
  out << "  frames " << s.frames << ", " << (h.domain() == Domain::time ? "duration " : "length ")
      << num(extent) << " " << h.axis_unit() << "\n";
  out << "  channel unit count min max mean rms nonfinite\n";
  auto names = h.names();
  auto units = h.units();
  for (std::size_t c = 0; c < s.channels.size(); ++c) {
    const auto& st = s.channels[c];
    out << "  " << cli::printable(names[c]) << " " << cli::printable(units[c]) << " " << st.count()
        << " " << num(st.min()) << " " << num(st.max()) << " " << num(st.mean()) << " "
        << num(st.rms()) << " " << st.nonfinite() << "\n";
  }
  return out.str();
}

std::string summary_json(const StreamSummary& s) {
  const Header& h = s.header;
  json::Array header;
  for (const auto& e : h.entries()) header.add(json::Array().add(e.key).add(e.value));
  json::Array channels;
  auto names = h.names();
  auto units = h.units();
  for (std::size_t c = 0; c < s.channels.size(); ++c) {
    const auto& st = s.channels[c];
    channels.add(json::Object()
                     .add("name", names[c])
                     .add("unit", units[c])
                     .add("count", st.count())
                     .add("min", st.min())
                     .add("max", st.max())
                     .add("mean", st.mean())
                     .add("rms", st.rms())
                     .add("nonfinite", st.nonfinite()));
  }
  return json::Object()
             .add("source", s.source)
             .add("header", header)
             .add("frames", s.frames)
             .add("domain", to_string(h.domain()))
             .add("rate", h.rate())
             .add("start", h.start())
             .add("extent", static_cast<double>(s.frames) / h.rate())
             .add("channels", channels)
             .str() +
         "\n";
}

std::vector<ChannelPair> default_pairs(const Header& a, const Header& b) {
  if (a.channels() == 1 && b.channels() == 1) return {{0, 0}};
  std::vector<ChannelPair> pairs;
  auto na = a.names();
  auto nb = b.names();
  for (std::size_t i = 0; i < na.size(); ++i)
    for (std::size_t j = 0; j < nb.size(); ++j)
      if (na[i] == nb[j] && !stage::is_companion(na[i]))
        pairs.push_back({static_cast<int>(i), static_cast<int>(j)});
  if (pairs.empty())
    throw DataError("the streams have no channel name in common; choose with --channels A B");
  return pairs;
}

Span stream_span(const std::string& path) {
  Input in(path);
  StreamReader r(in, StreamReader::Options{.allow_nonfinite = true});
  Frames block;
  while (r.read(block)) {
  }
  if (r.frames_read() == 0) throw DataError(r.source(), "an empty stream has no span");
  return {r.header().start(), r.header().axis(r.frames_read() - 1)};
}

std::vector<ChannelComparison> compare_streams(StreamReader& reader_a, StreamReader& reader_b,
                                               const std::vector<ChannelPair>& pairs,
                                               std::optional<Span> within) {
  std::vector<int> cols_a, cols_b;
  for (const auto& p : pairs) cols_a.push_back(p.a), cols_b.push_back(p.b);
  ComparedReader a(reader_a, cols_a), b(reader_b, cols_b);
  const Header &ha = reader_a.header(), &hb = reader_b.header();
  auto [skip_a, skip_b] = common_start(ha, hb, a.source(), b.source());
  // Frames of a's grid (from the common start) before and inside `within`; a sample on a
  // boundary (to 1e-6 of a sample) is inside.
  Eigen::Index limit = std::numeric_limits<Eigen::Index>::max();
  if (within) {
    const double rate = ha.rate(), t0 = ha.axis(skip_a);
    const auto before =
        static_cast<Eigen::Index>(std::max(0.0, std::ceil((within->start - t0) * rate - 1e-6)));
    skip_a += before;
    skip_b += before;
    const double last = (within->end - ha.axis(skip_a)) * rate + 1e-6;
    limit = last < 0 ? 0 : static_cast<Eigen::Index>(std::floor(last)) + 1;
  }
  a.skip(skip_a);
  b.skip(skip_b);
  std::vector<ComparisonAccumulator> acc(pairs.size());
  std::int64_t frames = 0;
  Frames ba, bb;
  for (Eigen::Index done = 0; done < limit;) {
    const Eigen::Index na = a.read(ba, std::min(limit - done, kBlockFrames));
    done += na;
    if (na == 0) break;
    const Eigen::Index nb = b.read(bb, na);  // b in lockstep with a
    frames += nb;
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      const int va = a.valid_of(pairs[p].a), vb = b.valid_of(pairs[p].b);
      for (Eigen::Index i = 0; i < nb; ++i)
        if ((va < 0 || stage::is_valid(ba(i, va))) && (vb < 0 || stage::is_valid(bb(i, vb))))
          acc[p].add(ba(i, pairs[p].a), bb(i, pairs[p].b));
    }
    if (nb < na) break;
  }
  if (pairs.empty() || frames == 0)
    throw DataError(a.source() + " and " + b.source() + ": no common span");
  std::vector<ChannelComparison> out;
  auto names_a = ha.names(), names_b = hb.names(), units = ha.units();
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const int va = a.valid_of(pairs[p].a), vb = b.valid_of(pairs[p].b);
    ChannelComparison c{names_a[pairs[p].a], names_b[pairs[p].b], units[pairs[p].a],
                        acc[p].result(),     va >= 0 || vb >= 0,  frames};
    if (c.has_valid && c.stats.count == 0) {
      const std::string source = va >= 0 && vb >= 0 ? a.source() + " and " + b.source()
                                 : va >= 0          ? a.source()
                                                    : b.source();
      const std::string companions = va >= 0 && vb >= 0 ? names_a[va] + " and " + names_b[vb]
                                                        : (va >= 0 ? names_a[va] : names_b[vb]);
      throw DataError(source, "no sample of the compared span (" + std::to_string(frames) +
                                  " frames) is valid by " + companions + ": nothing to score");
    }
    out.push_back(std::move(c));
  }
  return out;
}

namespace {
bool any_valid(const std::vector<ChannelComparison>& cs) {
  for (const auto& c : cs)
    if (c.has_valid) return true;
  return false;
}
}  // namespace

std::string comparison_text(const std::vector<ChannelComparison>& cs) {
  std::ostringstream out;
  // The valid fraction only where a companion exists: without one the table is as it always was.
  const bool valid = any_valid(cs);
  out << "channel_a channel_b count rmse mae max_abs_error correlation rms_a rms_b"
      << (valid ? " valid_fraction" : "") << "\n";
  for (const auto& c : cs) {
    out << c.name_a << " " << c.name_b << " " << c.stats.count << " " << num(c.stats.rmse) << " "
        << num(c.stats.mae) << " " << num(c.stats.max_abs_error) << " " << num(c.stats.correlation)
        << " " << num(c.stats.rms_a) << " " << num(c.stats.rms_b);
    if (valid) out << " " << num(c.valid_fraction());
    out << "\n";
  }
  return out.str();
}

std::string comparison_json(const std::vector<ChannelComparison>& cs) {
  json::Array out;
  const bool valid = any_valid(cs);
  for (const auto& c : cs) {
    json::Object o;
    o.add("channel_a", c.name_a)
        .add("channel_b", c.name_b)
        .add("unit", c.unit)
        .add("count", c.stats.count)
        .add("rmse", c.stats.rmse)
        .add("mae", c.stats.mae)
        .add("max_abs_error", c.stats.max_abs_error)
        .add("correlation", c.stats.correlation)
        .add("rms_a", c.stats.rms_a)
        .add("rms_b", c.stats.rms_b);
    if (valid) o.add("valid_frames", c.stats.count).add("valid_fraction", c.valid_fraction());
    out.add(o);
  }
  return out.str() + "\n";
}

void InfoOptions::register_on(cli::Parser& p) {
  p.flag("json", &json, "print one JSON object per stream, one per line");
  p.positional(&files, "FILE");
}

void info(const InfoOptions& o, Output& out) {
  for (const auto& file : o.files.empty() ? std::vector<std::string>{"-"} : o.files) {
    Input in(file);
    StreamReader reader(in, {.allow_nonfinite = true});
    const StreamSummary summary = summarize(reader);
    out.write(o.json ? summary_json(summary) : summary_text(summary));
  }
}

void CompareOptions::register_on(cli::Parser& p) {
  p.option("channel", &channel, "NAME", "compare channel NAME of A with NAME of B");
  p.option("channels", 2, "NAME_A NAME_B", "compare NAME_A of A with NAME_B of B",
           [this](auto v) { channel_a = v[0], channel_b = v[1]; });
  p.option("within", &within, "C", "compare only where stream C has frames too");
  p.flag("json", &json, "print JSON");
  p.positional(&files, "A B", 2, 2);
}

void CompareOptions::validate() const {
  if (!channel.empty() && !channel_a.empty())
    throw UsageError("give --channel or --channels, not both");
  if (files.size() == 2 && files[0] == "-" && files[1] == "-")
    throw UsageError("only one of A and B can be standard input");
}

std::string compare(const CompareOptions& o) {
  o.validate();
  Input in_a(o.files[0]), in_b(o.files[1]);
  // Non-finite samples are judged by compare_streams: a companion's, or an invalid sample's, pass.
  StreamReader a(in_a, {.allow_nonfinite = true}), b(in_b, {.allow_nonfinite = true});
  auto index = [](const StreamReader& r, const std::string& name) {
    return with_source(r.source(), [&] { return r.header().channel_index(name); });
  };
  std::vector<ChannelPair> pairs;
  if (!o.channel.empty())
    pairs.push_back({index(a, o.channel), index(b, o.channel)});
  else if (!o.channel_a.empty())
    pairs.push_back({index(a, o.channel_a), index(b, o.channel_b)});
  else
    pairs = with_source(a.source() + " and " + b.source(),
                        [&] { return default_pairs(a.header(), b.header()); });
  std::optional<Span> span;
  if (!o.within.empty()) span = stream_span(o.within);
  const auto result = compare_streams(a, b, pairs, span);
  return o.json ? comparison_json(result) : comparison_text(result);
}

}  // namespace rtw
