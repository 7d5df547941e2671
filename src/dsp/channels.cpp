// The allocator setting of the block filters (rtw/dsp/channels.hpp).
#include "rtw/dsp/channels.hpp"

#include <malloc.h>

namespace rtw::dsp {

void keep_freed_memory() {
#ifdef M_MMAP_THRESHOLD
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

}  // namespace rtw::dsp
