// libFuzzer harness for the RTW header parser: any input either parses or throws DataError,
// and what parses survives serialize -> parse unchanged.
#include <cstdint>
#include <string>

#include "rtw/error.hpp"
#include "rtw/stream/stream.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    rtw::Header h = rtw::Header::parse(text);
    std::string s = h.serialize();
    rtw::Header back = rtw::Header::parse(std::string_view(s).substr(5, s.size() - 7));
    if (back.serialize() != s) __builtin_trap();
    (void)h.names();
    (void)h.units();
    (void)h.frame_bytes();
  } catch (const rtw::DataError&) {
  }
  return 0;
}
