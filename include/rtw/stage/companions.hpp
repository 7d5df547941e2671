// The companions of an estimated channel NAME (rtw-stream(5) "Trust channels"):
// NAME_valid (1 where the estimate is valid, anything else where not) and NAME_sd (the predicted
// standard deviation of its error, in NAME's unit). Every program that writes or reads them
// finds them here.
#pragma once

#include <optional>
#include <string>

#include "rtw/stream/stream.hpp"

namespace rtw::stage {

inline const std::string kValidSuffix = "_valid";
inline const std::string kSdSuffix = "_sd";

// The column of channel `column`'s validity / SD companion in `h`, if the stream has one.
std::optional<int> valid_column(const Header& h, int column);
std::optional<int> sd_column(const Header& h, int column);
// A sample of a validity channel marks a valid estimate only when it is exactly 1: a 0, a NaN or
// a value a careless resampler made in between all mean "not valid".
inline bool is_valid(double v) {
  return v == 1.0;
}
// A channel named NAME_valid or NAME_sd (a companion, never filtered or integrated by default).
bool is_companion(const std::string& name);
// A validity companion (NAME_valid), an SD companion (NAME_sd): what a resampler carries as
// such rather than as a signal.
bool is_validity(const std::string& name);
bool is_sd(const std::string& name);

}  // namespace rtw::stage
