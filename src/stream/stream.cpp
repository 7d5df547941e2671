// The RTW stream format: header, reader and writer, the only code that knows its bytes.
#include "rtw/stream/stream.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <set>

#include "rtw/error.hpp"
#include "rtw/io/keyvalues.hpp"

namespace rtw {

static_assert(std::endian::native == std::endian::little,
              "the RTW stream is little-endian; this port reads and writes bytes as they are");

namespace {

bool valid_key(std::string_view k) {
  if (k.empty() || k[0] < 'a' || k[0] > 'z') return false;
  return std::all_of(k.begin(), k.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  });
}

bool valid_name(std::string_view n) {
  return !n.empty() && std::all_of(n.begin(), n.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-';
  });
}

// Well-formed UTF-8 without NUL (newline cannot occur inside a line).
bool valid_utf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    auto c = static_cast<unsigned char>(s[i]);
    if (c == 0) return false;
    int extra = c < 0x80           ? 0
                : (c >> 5) == 0x6  ? 1
                : (c >> 4) == 0xE  ? 2
                : (c >> 3) == 0x1E ? 3
                                   : -1;
    if (extra < 0 || (extra == 1 && c < 0xC2)) return false;
    if (extra > 0 && i + extra >= s.size()) return false;
    for (int k = 1; k <= extra; ++k)
      if ((static_cast<unsigned char>(s[i + k]) & 0xC0) != 0x80) return false;
    i += 1 + extra;
  }
  return true;
}

std::vector<std::string> split_words(std::string_view s) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
    if (j > i) out.emplace_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

std::string join(const std::vector<std::string>& words) {
  std::string out;
  for (const auto& w : words) {
    if (!out.empty()) out += ' ';
    out += w;
  }
  return out;
}

[[noreturn]] void bad(const std::string& what) {
  throw DataError(what);
}

}  // namespace

std::string to_string(SampleFormat f) {
  return f == SampleFormat::f32 ? "f32" : "f64";
}
std::string to_string(Domain d) {
  return d == Domain::time ? "time" : "space";
}

std::string format_number(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::optional<double> parse_number(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return std::nullopt;
  double v = 0;
  auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec == std::errc::result_out_of_range) {
    // Overflow reads as +-inf and underflow as 0, as strtod does.
    errno = 0;
    v = std::strtod(std::string(text).c_str(), nullptr);
    return v;
  }
  if (r.ec != std::errc() || r.ptr != text.data() + text.size()) return std::nullopt;
  return v;
}

Header Header::parse(std::string_view lines) {
  io::KeyValueRules rules;
  rules.first_line = 2;  // line 1 is the magic
  rules.separator = ":";
  rules.space = " \t";
  rules.may_repeat = [](std::string_view key) { return key == "history"; };
  rules.line_word = "header line";
  Header h;
  const io::KeyValues kv = io::KeyValues::parse(lines, rules);
  for (const auto& e : kv.entries()) {
    const std::string where = "header line " + std::to_string(e.line);
    if (!valid_key(e.key)) bad(where + ": bad key '" + e.key + "'");
    if (!valid_utf8(e.value)) bad(where + ": value is not UTF-8 text");
    h.entries_.push_back({e.key, e.value});
  }
  h.validate();
  return h;
}

Header Header::make(int channels, Domain domain, double rate, SampleFormat format) {
  Header h;
  h.set("channels", std::to_string(channels));
  h.set_format(format);
  h.set_domain(domain);
  h.set_rate(rate);
  h.validate();
  return h;
}

std::string Header::serialize() const {
  std::string out = "RTW1\n";
  for (const auto& e : entries_) out += io::KeyValues::line(e.key, e.value);
  out += "\n";
  if (out.size() > kMaxHeaderBytes) bad("header exceeds 64 KiB");
  return out;
}

void Header::validate() const {
  for (const char* key : {"channels", "format", "domain", "rate"})
    if (!get(key)) bad(std::string("missing required key '") + key + "'");
  int n = channels();
  format();
  domain();
  rate();
  start();
  if (auto v = get("names")) {
    auto words = split_words(*v);
    if (static_cast<int>(words.size()) != n)
      bad("'names' has " + std::to_string(words.size()) + " names for " + std::to_string(n) +
          " channels");
    std::set<std::string> unique;
    for (const auto& w : words) {
      if (!valid_name(w)) bad("'names': bad channel name '" + w + "'");
      if (!unique.insert(w).second) bad("'names': channel name '" + w + "' repeated");
    }
  }
  if (auto v = get("units"); v && static_cast<int>(split_words(*v).size()) != n)
    bad("'units' has " + std::to_string(split_words(*v).size()) + " units for " +
        std::to_string(n) + " channels");
}

std::optional<std::string> Header::get(std::string_view key) const {
  for (const auto& e : entries_)
    if (e.key == key) return e.value;
  return std::nullopt;
}

void Header::set(std::string_view key, std::string value) {
  for (auto& e : entries_)
    if (e.key == key && key != "history") {
      e.value = std::move(value);
      return;
    }
  entries_.push_back({std::string(key), std::move(value)});
}

void Header::erase(std::string_view key) {
  std::erase_if(entries_, [&](const Entry& e) { return e.key == key; });
}

void Header::add_history(std::string command_line) {
  entries_.push_back({"history", std::move(command_line)});
}

std::vector<std::string> Header::history() const {
  std::vector<std::string> out;
  for (const auto& e : entries_)
    if (e.key == "history") out.push_back(e.value);
  return out;
}

int Header::channels() const {
  auto v = get("channels");
  if (!v) bad("missing required key 'channels'");
  int n = 0;
  auto r = std::from_chars(v->data(), v->data() + v->size(), n);
  if (r.ec != std::errc() || r.ptr != v->data() + v->size() || n < 1 || n > kMaxChannels)
    bad("'channels' must be a whole number from 1 to 4096, not '" + *v + "'");
  return n;
}

std::optional<SampleFormat> parse_format(std::string_view v) {
  if (v == "f32") return SampleFormat::f32;
  if (v == "f64") return SampleFormat::f64;
  return std::nullopt;
}

std::optional<Domain> parse_domain(std::string_view v) {
  if (v == "time") return Domain::time;
  if (v == "space") return Domain::space;
  return std::nullopt;
}

SampleFormat Header::format() const {
  auto v = get("format").value_or("");
  if (auto f = parse_format(v)) return *f;
  bad("'format' must be f32 or f64, not '" + v + "'");
}

Domain Header::domain() const {
  auto v = get("domain").value_or("");
  if (auto d = parse_domain(v)) return *d;
  bad("'domain' must be time or space, not '" + v + "'");
}

bool valid_rate(double r) {
  return std::isnormal(r) && r >= kMinRate && r <= kMaxRate;
}

double Header::rate() const {
  auto v = get("rate").value_or("");
  auto r = parse_number(v);
  if (!r || !valid_rate(*r)) bad("'rate' must be a number from 1e-06 to 1e+09, not '" + v + "'");
  return *r;
}

double Header::start() const {
  auto v = get("start");
  if (!v) return 0.0;
  auto r = parse_number(*v);
  if (!r || !std::isfinite(*r)) bad("'start' must be a finite number, not '" + *v + "'");
  return *r;
}

std::vector<std::string> Header::names() const {
  if (auto v = get("names")) return split_words(*v);
  std::vector<std::string> out;
  for (int i = 0; i < channels(); ++i) out.push_back("ch" + std::to_string(i));
  return out;
}

std::vector<std::string> Header::units() const {
  if (auto v = get("units")) return split_words(*v);
  return std::vector<std::string>(static_cast<std::size_t>(channels()), "-");
}

std::size_t Header::frame_bytes() const {
  return static_cast<std::size_t>(channels()) * (format() == SampleFormat::f32 ? 4 : 8);
}

void Header::set_channels(const std::vector<std::string>& names,
                          const std::vector<std::string>& units) {
  if (names.size() > kMaxChannels)
    bad("the stream would have " + std::to_string(names.size()) + " channels, more than " +
        std::to_string(kMaxChannels));
  if (names.size() != units.size() || names.empty()) bad("channel names and units do not match");
  for (const auto& n : names)
    if (!valid_name(n)) bad("bad channel name '" + n + "' (names are made of A-Z a-z 0-9 _ . -)");
  for (const auto& u : units)
    if (u.find_first_of(" \t") != std::string::npos) bad("unit '" + u + "' contains a space");
  set("channels", std::to_string(names.size()));
  set("names", join(names));
  auto u = units;
  for (auto& s : u)
    if (s.empty()) s = "-";
  set("units", join(u));
  validate();
}

void Header::add_channel(const std::string& name, const std::string& unit) {
  auto n = names();
  auto u = units();
  n.push_back(name);
  u.push_back(unit);
  set_channels(n, u);
}

void Header::remove_channel(int index) {
  auto n = names();
  auto u = units();
  n.erase(n.begin() + index);
  u.erase(u.begin() + index);
  set_channels(n, u);
}

std::optional<int> Header::find_channel(std::string_view name_or_index) const {
  auto n = names();
  for (std::size_t i = 0; i < n.size(); ++i)
    if (n[i] == name_or_index) return static_cast<int>(i);
  int idx = -1;
  auto r = std::from_chars(name_or_index.data(), name_or_index.data() + name_or_index.size(), idx);
  if (r.ec == std::errc() && r.ptr == name_or_index.data() + name_or_index.size() && idx >= 0 &&
      idx < static_cast<int>(n.size()))
    return idx;
  return std::nullopt;
}

int Header::channel_index(std::string_view name_or_index) const {
  if (auto c = find_channel(name_or_index)) return *c;
  bad("no channel '" + std::string(name_or_index) + "' (channels: " + join(names()) + ")");
}

StreamReader::StreamReader(Input& in, Options options) : in_(in), options_(options) {
  std::string line, text;
  std::size_t total = 0;
  // Reads one header line within what is left of the 64 KiB budget.
  auto next_line = [&]() {
    bool got = false;
    try {
      got = in_.read_line(line, kMaxHeaderBytes - total);
    } catch (const DataError& e) {
      // Only a line past the budget is a header too long; a read error is what it is.
      if (!std::string_view(e.what()).starts_with("line longer")) throw;
      throw DataError(in_.name(), "header exceeds 64 KiB");
    }
    total += line.size() + 1;
    if (got && total > kMaxHeaderBytes) throw DataError(in_.name(), "header exceeds 64 KiB");
    return got;
  };
  if (!next_line()) throw DataError(in_.name(), "empty input");
  if (line != "RTW1")
    throw DataError(in_.name(), "not an RTW stream (the first line is not 'RTW1')");
  for (;;) {
    if (!next_line()) throw DataError(in_.name(), "header has no ending empty line");
    if (line.empty()) break;
    text += line;
    text += '\n';
  }
  if (!text.empty()) text.pop_back();
  header_ = with_source(in_.name(), [&] { return Header::parse(text); });
}

StreamReader::StreamReader(Input& in, const Header& header, Options options)
    : in_(in), options_(options), header_(header) {
  header_.validate();
}

Eigen::Index StreamReader::read(Frames& block, Eigen::Index max_frames) {
  const int channels = header_.channels();
  const std::size_t frame = header_.frame_bytes();
  const bool f64 = header_.format() == SampleFormat::f64;
  max_frames = std::max<Eigen::Index>(1, std::min(max_frames, kBlockSamples / channels));
  block.resize(max_frames, channels);
  std::size_t want = static_cast<std::size_t>(max_frames) * frame;
  char* dst = reinterpret_cast<char*>(block.data());
  if (!f64) {
    bytes_.resize(want);
    dst = bytes_.data();
  }
  std::size_t got = in_.read(dst, want);
  if (got % frame != 0)
    throw DataError(in_.name(), "truncated last frame: " + std::to_string(got % frame) +
                                    " bytes left over (a frame is " + std::to_string(frame) +
                                    " bytes)");
  auto n = static_cast<Eigen::Index>(got / frame);
  if (!f64) {
    const auto count = static_cast<std::size_t>(n) * channels;
    double* out = block.data();
    for (std::size_t i = 0; i < count; ++i) {
      float v;
      std::memcpy(&v, bytes_.data() + 4 * i, 4);
      out[i] = v;
    }
  }
  if (!options_.allow_nonfinite) check_finite(block, n);
  block.conservativeResize(n, channels);
  frames_read_ += n;
  return n;
}

void StreamReader::check_finite(const Frames& block, Eigen::Index n) const {
  if (block.topRows(n).allFinite()) return;
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index c = 0; c < block.cols(); ++c)
      if (!std::isfinite(block(i, c)))
        throw DataError(in_.name(), "channel " + header_.names()[c] + " sample " +
                                        std::to_string(frames_read_ + i) + " is " +
                                        (std::isnan(block(i, c)) ? "NaN" : "infinite") +
                                        " (rtw-info counts non-finite values)");
}

Frames StreamReader::read_all() {
  Frames all(0, header_.channels()), block;
  while (Eigen::Index n = read(block, kBlockFrames * 4)) {
    Eigen::Index old = all.rows();
    all.conservativeResize(old + n, Eigen::NoChange);
    all.bottomRows(n) = block;
  }
  return all;
}

StreamWriter::StreamWriter(Output& out, const Header& header, Options options)
    : StreamWriter(out, header, true, options) {}

StreamWriter StreamWriter::raw(Output& out, const Header& header, Options options) {
  return StreamWriter(out, header, false, options);
}

StreamWriter::StreamWriter(Output& out, const Header& header, bool with_header, Options options)
    : out_(out), header_(header), options_(options) {
  header_.validate();
  if (!with_header) return;
  std::string text;
  try {
    text = header_.serialize();
  } catch (const DataError&) {
    // The input header was within the limit; what this program adds (a history line, channel
    // names) is not.
    std::size_t bytes = 7;
    for (const auto& e : header_.entries()) bytes += e.key.size() + e.value.size() + 3;
    throw DataError(out_.name(), "the output header would be " + std::to_string(bytes) +
                                     " bytes, more than the 64 KiB a stream header may have");
  }
  out_.write(text);
}

void StreamWriter::refuse(Eigen::Index row, Eigen::Index col, double v) const {
  const std::string where = "output channel " + header_.names()[static_cast<std::size_t>(col)] +
                            " sample " + std::to_string(frames_written_ + row);
  // No source: the driver names the input, whose values the computation could not carry.
  if (std::isfinite(v))
    throw DataError(where + " is " + format_number(v) + ", beyond the f32 range (use f64)");
  throw DataError(where + " would be " + (std::isnan(v) ? "NaN" : "infinite") +
                  ": the computation overflowed (the input's values are too large for it)");
}

void StreamWriter::write(const Eigen::Ref<const Frames>& block) {
  if (block.cols() != header_.channels())
    throw DataError(out_.name(), "internal: block has " + std::to_string(block.cols()) +
                                     " channels, header " + std::to_string(header_.channels()));
  if (!options_.allow_nonfinite && !block.allFinite())
    for (Eigen::Index i = 0; i < block.rows(); ++i)
      for (Eigen::Index c = 0; c < block.cols(); ++c)
        if (!std::isfinite(block(i, c))) refuse(i, c, block(i, c));
  const std::size_t count = static_cast<std::size_t>(block.size());
  if (header_.format() == SampleFormat::f64) {
    if (block.outerStride() == block.cols()) {
      out_.write(block.data(), count * 8);
    } else {
      for (Eigen::Index i = 0; i < block.rows(); ++i)
        out_.write(block.row(i).data(), block.cols() * 8);
    }
  } else {
    bytes_.resize(count * 4);
    std::size_t k = 0;
    for (Eigen::Index i = 0; i < block.rows(); ++i)
      for (Eigen::Index c = 0; c < block.cols(); ++c, ++k) {
        const double d = block(i, c);
        auto v = static_cast<float>(d);
        if (std::isinf(v) && std::isfinite(d)) refuse(i, c, d);
        std::memcpy(bytes_.data() + 4 * k, &v, 4);
      }
    out_.write(bytes_.data(), bytes_.size());
  }
  frames_written_ += block.rows();
}

Signal read_signal(const std::string& path, StreamReader::Options options) {
  Input in(path);
  StreamReader reader(in, options);
  return {reader.header(), reader.read_all()};
}

}  // namespace rtw
