// The companions of an estimated channel (rtw/stage/companions.hpp).
#include "rtw/stage/companions.hpp"

namespace rtw::stage {

namespace {
std::optional<int> companion(const Header& h, int column, const std::string& suffix) {
  const auto names = h.names();
  if (column < 0 || column >= static_cast<int>(names.size())) return std::nullopt;
  const std::string want = names[static_cast<std::size_t>(column)] + suffix;
  for (std::size_t c = 0; c < names.size(); ++c)
    if (names[c] == want) return static_cast<int>(c);
  return std::nullopt;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() > suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
}  // namespace

std::optional<int> valid_column(const Header& h, int column) {
  return companion(h, column, kValidSuffix);
}

std::optional<int> sd_column(const Header& h, int column) {
  return companion(h, column, kSdSuffix);
}

bool is_companion(const std::string& name) {
  return is_validity(name) || is_sd(name);
}

bool is_validity(const std::string& name) {
  return ends_with(name, kValidSuffix);
}

bool is_sd(const std::string& name) {
  return ends_with(name, kSdSuffix);
}

}  // namespace rtw::stage
