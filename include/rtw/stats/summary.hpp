// What rtw-info and rtw-compare report: per-channel statistics of a stream, and error measures
// between the channels of two streams over their common span.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rtw/io/io.hpp"
#include "rtw/stats/stats.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw {

struct StreamSummary {
  std::string source;
  Header header;
  Eigen::Index frames = 0;
  std::vector<ChannelStats> channels;
};

// Reads the rest of the stream (which should allow non-finite samples: they are counted).
StreamSummary summarize(StreamReader& in);
std::string summary_text(const StreamSummary& s);
std::string summary_json(const StreamSummary& s);

struct ChannelPair {
  int a, b;
};

struct ChannelComparison {
  std::string name_a, name_b, unit;
  Comparison stats;  // over the samples scored (valid in both, where a companion says)
  // Whether A's or B's channel has a validity companion (NAME_valid, rtw/stage/companions.hpp),
  // and the frames of the compared span: stats.count of them were valid in both and scored.
  bool has_valid = false;
  std::int64_t frames = 0;
  double valid_fraction() const {
    return frames > 0 ? static_cast<double>(stats.count) / static_cast<double>(frames) : 0.0;
  }
};

// An axis span [start, end] (s or m), both ends included.
struct Span {
  double start, end;
};
// The span a stream's frames cover (reads it through). Throws DataError for an empty stream.
Span stream_span(const std::string& path);

// Compares the given channel pairs sample by sample over the span both streams cover (and, if
// given, `within` covers too: a score kept to where a reference exists). Refuses streams whose
// domain or rate differ, or whose sample grids are offset by part of a sample. Where a compared
// channel has a validity companion in its stream (A's, B's or both), only the samples valid in
// both are scored (DataError naming the file when none is). A non-finite sample is refused (as
// StreamReader refuses it, the readers may allow them) except in a companion channel and where
// the compared channel's companion marks it invalid.
std::vector<ChannelComparison> compare_streams(StreamReader& a, StreamReader& b,
                                               const std::vector<ChannelPair>& pairs,
                                               std::optional<Span> within = std::nullopt);
// The pairs rtw-compare takes by default: channels of the same name in both but the trust
// companions (NAME_valid, NAME_sd: they go with their channel), or the only channel of each.
std::vector<ChannelPair> default_pairs(const Header& a, const Header& b);
std::string comparison_text(const std::vector<ChannelComparison>& c);
std::string comparison_json(const std::vector<ChannelComparison>& c);

// rtw-info's options.
struct InfoOptions {
  bool json = false;
  std::vector<std::string> files;  // none: standard input
  void register_on(cli::Parser& p);
};
// rtw-info: the summary of every file written to `out` as it is read, as text or one JSON
// object per line.
void info(const InfoOptions& o, Output& out);

// rtw-compare's options.
struct CompareOptions {
  bool json = false;
  std::string channel, channel_a, channel_b, within;
  std::vector<std::string> files;  // A and B
  void register_on(cli::Parser& p);
  void validate() const;  // UsageError
};
// rtw-compare: the comparison of the two files, as text or JSON.
std::string compare(const CompareOptions& o);

}  // namespace rtw
