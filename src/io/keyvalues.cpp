// The one reader and printer of `key: value` lines (rtw/io/keyvalues.hpp).
#include "rtw/io/keyvalues.hpp"

#include "rtw/error.hpp"

namespace rtw::io {

namespace {

std::string_view trim(std::string_view s, std::string_view space) {
  const auto b = s.find_first_not_of(space);
  if (b == std::string_view::npos) return {};
  return s.substr(b, s.find_last_not_of(space) - b + 1);
}

// The line as an error quotes it: a damaged file's line may be long binary.
std::string quoted(std::string_view s) {
  constexpr std::size_t kMax = 80;
  return "'" + std::string(s.substr(0, kMax)) + (s.size() > kMax ? "...'" : "'");
}

}  // namespace

KeyValues KeyValues::parse(std::string_view text, const KeyValueRules& rules) {
  KeyValues out;
  int line_no = rules.first_line - 1;
  auto fail = [&](const std::string& what) {
    throw DataError(std::string(rules.line_word) + " " + std::to_string(line_no) + ": " + what);
  };
  while (!text.empty()) {
    ++line_no;
    const std::size_t nl = text.find('\n');
    std::string_view line = text.substr(0, nl);
    text.remove_prefix(nl == std::string_view::npos ? text.size() : nl + 1);
    if (rules.hand_written) {
      line = trim(line.substr(0, line.find('#')), rules.space);
      if (line.empty()) continue;
    }
    const std::size_t sep = line.find(rules.separator);
    std::string_view key = sep == std::string_view::npos ? "" : line.substr(0, sep);
    if (rules.hand_written) key = trim(key, rules.space);
    if (key.empty()) fail("expected 'key: value', got " + quoted(line));
    const std::string_view value = trim(line.substr(sep + rules.separator.size()), rules.space);
    if (!(rules.may_repeat && rules.may_repeat(key)))
      if (const KeyValue* first = out.find(key))
        fail(std::string(rules.key_word) + " '" + std::string(key) + "' repeated (first on line " +
             std::to_string(first->line) + ")");
    out.entries_.push_back({std::string(key), std::string(value), line_no});
  }
  return out;
}

const KeyValue* KeyValues::find(std::string_view key) const {
  for (const auto& e : entries_)
    if (e.key == key) return &e;
  return nullptr;
}

std::optional<std::string> KeyValues::get(std::string_view key) const {
  if (const KeyValue* e = find(key)) return e->value;
  return std::nullopt;
}

std::vector<std::string> KeyValues::all(std::string_view key) const {
  std::vector<std::string> out;
  for (const auto& e : entries_)
    if (e.key == key) out.push_back(e.value);
  return out;
}

void KeyValues::add(std::string key, std::string value) {
  entries_.push_back({std::move(key), std::move(value), 0});
}

std::string KeyValues::print() const {
  std::string out;
  for (const auto& e : entries_) out += line(e.key, e.value);
  return out;
}

std::string KeyValues::line(std::string_view key, std::string_view value) {
  std::string out;
  out.reserve(key.size() + value.size() + 3);
  out += key;
  out += ": ";
  for (char c : value) out += c == '\n' ? ' ' : c;
  out += '\n';
  return out;
}

}  // namespace rtw::io
