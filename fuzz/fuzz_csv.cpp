// libFuzzer harness for the CSV reader: any input either reads or throws DataError.
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <string>
#include <vector>

#include "rtw/convert/csv.hpp"
#include "rtw/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  int fd = memfd_create("csv", 0);
  if (fd < 0 || write(fd, data, size) != static_cast<ssize_t>(size)) __builtin_trap();
  try {
    rtw::Input in("/proc/self/fd/" + std::to_string(fd));
    rtw::CsvReader csv(in);
    std::vector<double> row;
    while (csv.next(row))
      if (row.size() != csv.columns().size()) __builtin_trap();
  } catch (const rtw::DataError&) {
  }
  close(fd);
  return 0;
}
