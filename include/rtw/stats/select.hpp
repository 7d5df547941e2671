// Exact order statistics of series too long to hold: a selection by histogram refinement over
// repeated passes of the data (the data are read again, not kept), in memory independent of the
// series' lengths. rtw-defects(1) takes its robust statistics over hour-long journeys this way
// (src/condition/defects_stream.cpp).
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

namespace rtw::stats {

// One pass over the data: the callee calls `visit(series, values, n)` for every stretch of every
// series, each value of each series exactly once per pass, in any order.
using SelectVisit = std::function<void(std::size_t series, const double* values, std::size_t n)>;
using SelectPass = std::function<void(const SelectVisit& visit)>;

// The median of each of `series` series as the condition tools take it: of the finite values
// (NaN and +-Inf left out), the element at rank floor(n / 2) of them sorted (what
// std::nth_element at begin + n / 2 gives); NaN for a series without finite values.
//
// Exact, by passes: the values are ordered by their bits (an order-preserving map of doubles
// to 64-bit keys); the first pass counts them in 65536 bins of the key's top 16 bits, each
// later pass in 65536 bins of the next 16 bits of the bin that holds the median, until the bin
// holds at most `collect` values, which the next pass gathers for std::nth_element (or all 64
// bits are fixed: the bin is one value). Typically two or three passes; at most five. Memory:
// 512 KiB per series still counting plus 8 bytes x `collect` per series gathering.
std::vector<double> exact_medians(std::size_t series, const SelectPass& pass,
                                  std::size_t collect = std::size_t{1} << 16);

// The passes exact_medians made in this thread's last call (for the tests).
int exact_medians_passes();

}  // namespace rtw::stats
