// Just enough JSON output for reports: quoted strings and numbers (non-finite as null).
#pragma once

#include <string>
#include <string_view>

namespace rtw::json {

std::string quote(std::string_view text);
std::string number(double v);

}  // namespace rtw::json
