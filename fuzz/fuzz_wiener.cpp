// libFuzzer harness for the rtw-wiener(5) response reader: any input either loads or throws
// DataError, and (run with -rss_limit_mb) a header never makes it allocate more than the file
// justifies.
#include <cstdint>
#include <string>

#include "rtw/error.hpp"
#include "rtw/wiener/wiener.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto r = rtw::wiener::parse_response(text, "fuzz.txt");
    // What loads is written as a response that loads to the same one. (Not the same bytes:
    // numbers are read in any decimal form, and the summary lines are recomputed.)
    const std::string once = rtw::wiener::serialize(r);
    if (rtw::wiener::serialize(rtw::wiener::parse_response(once, "once.txt")) != once)
      __builtin_trap();
  } catch (const rtw::DataError&) {
  }
  return 0;
}
