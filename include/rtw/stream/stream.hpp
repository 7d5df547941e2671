// The RTW stream, version 1 (see rtw-stream(5)): a text header, then interleaved little-endian
// samples. StreamReader and StreamWriter are the only code that knows the byte layout.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rtw/io/io.hpp"

namespace rtw {

enum class SampleFormat { f32, f64 };
enum class Domain { time, space };

// A block of samples: row i is frame i, column c is channel c (the stream's own layout).
using Frames = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

inline constexpr std::size_t kMaxHeaderBytes = 64 * 1024;
inline constexpr int kMaxChannels = 4096;
inline constexpr Eigen::Index kBlockFrames = 65536;  // default block size of the programs
// Most samples a block read holds (32 MB of doubles): a wide stream is read in fewer frames, so
// memory is a function of the channels and the block size, never 4096 x 65536 samples.
inline constexpr Eigen::Index kBlockSamples = Eigen::Index{1} << 22;
// The sample rates a stream may have, per second or per metre (rtw-stream(5)): one sample in
// 11.6 days (or 1000 km) to 1 GHz (or one per nanometre). Within them every sample's axis
// value, the duration and 1/rate are finite and normal.
inline constexpr double kMinRate = 1e-6, kMaxRate = 1e9;
// Whether r is such a rate (a normal, positive, finite number from kMinRate to kMaxRate).
bool valid_rate(double r);

std::string to_string(SampleFormat f);
std::string to_string(Domain d);
// "f32" | "f64", "time" | "space"; nullopt for anything else.
std::optional<SampleFormat> parse_format(std::string_view text);
std::optional<Domain> parse_domain(std::string_view text);
// Shortest text that reads back to the same double (std::to_chars).
std::string format_number(double v);
// Strict decimal parse of a whole string (C locale); nullopt if it is not one number.
std::optional<double> parse_number(std::string_view text);

// The header of a stream: ordered `key: value` entries. Typed accessors read the standard keys;
// every other key, and every `history` line, is kept in order and passed through.
class Header {
 public:
  struct Entry {
    std::string key, value;
  };

  // Parses the lines between "RTW1" and the empty line, and validates them. Throws DataError.
  static Header parse(std::string_view lines);
  // A header for a new stream with the required keys set.
  static Header make(int channels, Domain domain, double rate,
                     SampleFormat format = SampleFormat::f64);
  // "RTW1\n", one line per entry, "\n".
  std::string serialize() const;
  // Throws DataError if a required key is missing or any standard value is malformed.
  void validate() const;

  const std::vector<Entry>& entries() const { return entries_; }
  std::optional<std::string> get(std::string_view key) const;
  // Replaces the value of key (not `history`), or appends it.
  void set(std::string_view key, std::string value);
  void erase(std::string_view key);
  // Appends a `history` line: every program that writes a stream records its command line.
  void add_history(std::string command_line);
  std::vector<std::string> history() const;

  int channels() const;
  SampleFormat format() const;
  Domain domain() const;
  double rate() const;
  double start() const;
  std::vector<std::string> names() const;  // default ch0 ch1 ...
  std::vector<std::string> units() const;  // default "-" for every channel
  std::size_t frame_bytes() const;
  // Axis value (s or m) of frame i: start + i / rate.
  double axis(Eigen::Index i) const { return start() + static_cast<double>(i) / rate(); }
  std::string axis_unit() const { return domain() == Domain::time ? "s" : "m"; }

  void set_format(SampleFormat f) { set("format", to_string(f)); }
  void set_domain(Domain d) { set("domain", to_string(d)); }
  void set_rate(double rate) { set("rate", format_number(rate)); }
  void set_start(double start) { set("start", format_number(start)); }
  // Sets names and units together with `channels`, keeping the three consistent.
  void set_channels(const std::vector<std::string>& names, const std::vector<std::string>& units);
  void add_channel(const std::string& name, const std::string& unit);
  void remove_channel(int index);

  // Index of a channel given by name, or by index as a fallback; nullopt if there is none.
  std::optional<int> find_channel(std::string_view name_or_index) const;
  // The same, but throws DataError (no source) naming the channels there are.
  int channel_index(std::string_view name_or_index) const;

 private:
  std::vector<Entry> entries_;
};

// Reads a stream block by block. By default it refuses NaN and Inf samples (naming channel and
// sample index): every program that computes on samples wants that; rtw-info and rtw-convert
// allow them.
class StreamReader {
 public:
  struct Options {
    bool allow_nonfinite = false;
  };
  explicit StreamReader(Input& in) : StreamReader(in, Options{}) {}
  StreamReader(Input& in, Options options);
  // Headerless ("raw") samples laid out as `header` says.
  StreamReader(Input& in, const Header& header, Options options);

  const Header& header() const { return header_; }
  const std::string& source() const { return in_.name(); }
  // Reads up to max_frames frames (and at most kBlockSamples samples) into block (resized to
  // n x channels); returns n, 0 at the end.
  Eigen::Index read(Frames& block, Eigen::Index max_frames = kBlockFrames);
  // The rest of the stream in one block.
  Frames read_all();
  Eigen::Index frames_read() const { return frames_read_; }

 private:
  void check_finite(const Frames& block, Eigen::Index n) const;
  Input& in_;
  Options options_;
  Header header_;
  std::vector<char> bytes_;
  Eigen::Index frames_read_ = 0;
};

// Writes a stream: the header on construction, then blocks of frames. It refuses a header over
// 64 KiB ("the output header would be N bytes") and, by default, a non-finite sample: a program
// that computed one from finite input overflowed, and the next program would blame its own
// input. A finite sample beyond the f32 range is refused in any case (it would become inf).
struct StreamWriterOptions {
  bool allow_nonfinite = false;  // NaN and Inf pass (rtw-convert of data that has them)
};
class StreamWriter {
 public:
  using Options = StreamWriterOptions;

 private:
  StreamWriter(Output& out, const Header& header, bool with_header, Options options);

 public:
  StreamWriter(Output& out, const Header& header, Options options = {});
  // Headerless ("raw") output: the samples only, laid out as `header` says.
  static StreamWriter raw(Output& out, const Header& header, Options options = {});
  const Header& header() const { return header_; }
  void write(const Eigen::Ref<const Frames>& block);

 private:
  [[noreturn]] void refuse(Eigen::Index row, Eigen::Index col, double v) const;
  Output& out_;
  Header header_;
  Options options_;
  std::vector<char> bytes_;
  Eigen::Index frames_written_ = 0;
};

// Reads a whole stream from a path ("-" for stdin).
struct Signal {
  Header header;
  Frames frames;
};
Signal read_signal(const std::string& path, StreamReader::Options options = {});

}  // namespace rtw
