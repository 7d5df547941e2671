// The `key: value` text of rtw's formats (the stream header, .rtwm, rtw-wiener(5), the qcar
// params): one reader and one printer, so that their common rules (one entry per line, a key at
// most once unless the format allows repeats, line numbers in errors) are written once.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace rtw::io {

struct KeyValue {
  std::string key, value;
  int line = 0;  // where it was read (0 if added)
};

// What the formats differ in. The defaults are .rtwm's and rtw-wiener(5)'s.
struct KeyValueRules {
  // The number of the text's first line (a format's magic line may come before it).
  int first_line = 1;
  // The key ends at the first separator; the value is the rest with `space` trimmed from both
  // ends (the stream header: ":" and " \t"; .rtwm and rtw-wiener(5) keep the value verbatim).
  std::string_view separator = ": ";
  std::string_view space;
  // The key is trimmed of `space` too, '#' starts a comment and blank lines are skipped (the
  // qcar params, written by hand).
  bool hand_written = false;
  // Keys that may occur more than once (the `history` lines); every other key is refused the
  // second time. Unset: no key repeats.
  std::function<bool(std::string_view)> may_repeat;
  // How errors name a line and a key: "line 4: key 'rate' repeated" (the stream says "header
  // line", the qcar params "parameter").
  std::string_view line_word = "line";
  std::string_view key_word = "key";
};

class KeyValues {
 public:
  // Throws DataError (no source) naming the line: "line N: expected 'key: value', got '...'",
  // "line N: key 'K' repeated (first on line M)". The key is never empty.
  static KeyValues parse(std::string_view text, const KeyValueRules& rules = {});

  const std::vector<KeyValue>& entries() const { return entries_; }
  // The first entry of the key.
  const KeyValue* find(std::string_view key) const;
  std::optional<std::string> get(std::string_view key) const;
  // The values of every entry of the key, in order.
  std::vector<std::string> all(std::string_view key) const;

  void add(std::string key, std::string value);
  // One "key: value\n" line per entry.
  std::string print() const;
  // "key: value\n"; a newline in the value becomes a space, since a value cannot span lines.
  static std::string line(std::string_view key, std::string_view value);

 private:
  std::vector<KeyValue> entries_;
};

}  // namespace rtw::io
