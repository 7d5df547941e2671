// What align.cpp shares with the segment stage (segments.cpp): the channel pairs and align() on
// a run of a recording's frames. Not part of the library's interface.
#pragma once

#include <string>
#include <vector>

#include "rtw/align/align.hpp"

namespace rtw::align::detail {

struct Pair {
  int aba, ref;
  std::string out_name;
};

int find_channel(const Header& h, const std::string& name, const std::string& source);

// The stream already has position_recorded (aligned before): it is kept, not added again.
bool has_recorded_position(const Header& h);

// The channel pairs: as given, or aba_left/aba_right with profile_left/profile_right where
// the streams have them, or the first ABA channel with the first reference channel.
std::vector<Pair> choose_pairs(const Header& aba, const std::string& aba_src, const Header& ref,
                               const std::string& ref_src, const AlignOptions& o);

// The frames a pass needs near its segment: fewer are a position glitch into it.
Eigen::Index min_near_frames();

// align() on frames `offset` onwards of a recording (sample numbers are reported as the
// recording's); report.first_frame is the first kept frame, counted in `aba`. The options must
// have passed validate(o).
Signal align_frames(const Signal& aba, const std::string& aba_src, const Signal& ref,
                    const std::string& ref_src, const AlignOptions& o, AlignReport& report,
                    Eigen::Index offset);

}  // namespace rtw::align::detail
