// libFuzzer harness for the .rtwm model reader: any input either loads or throws DataError, and
// (run with -rss_limit_mb) a header never makes it allocate more than the file justifies.
#include <algorithm>
#include <cstdint>
#include <string>

#include "rtw/error.hpp"
#include "rtw/nn/model.hpp"

namespace {
// The header's lines (the magic, the keys, the blank line that ends it).
std::size_t header_lines(const std::string& bytes) {
  const auto end = bytes.find("\n\n");
  return static_cast<std::size_t>(std::count(bytes.begin(), bytes.begin() + end + 2, '\n'));
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  rtw::nn::Model m;
  try {
    m = rtw::nn::parse_model(bytes, "fuzz.rtwm");
  } catch (const rtw::DataError&) {
    return 0;
  }
  // The writer is canonical: what it writes loads and writes back the same bytes. The reader
  // may accept other spellings of a value ("0.20" for 0.2), so the input's own bytes need not
  // come back; but no line is dropped: the canonical header has the input's lines, less the
  // two 'none' linear paths of a version-2 file written as version 1.
  const std::string canonical = rtw::nn::serialize_model(m);
  try {
    if (rtw::nn::serialize_model(rtw::nn::parse_model(canonical, "canonical.rtwm")) != canonical)
      __builtin_trap();
  } catch (const rtw::DataError&) {
    __builtin_trap();
  }
  const bool v1 = canonical.compare(0, 5, "RTWM1") == 0 && bytes.compare(0, 5, "RTWM1") != 0;
  if (header_lines(canonical) + (v1 ? 2 : 0) != header_lines(bytes)) __builtin_trap();
  return 0;
}
