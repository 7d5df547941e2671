# `cmake --install` puts programs, man pages, headers and librtw with a package config in a
# prefix, and another CMake project can find_package(rtw) and use it.
source "$(dirname "$0")/lib.sh"
build="$RTW_BIN/.."
check cmake --install "$build" --prefix "$WORK/prefix"
for tool in "$RTW_BIN"/rtw-*; do
  [ -x "$WORK/prefix/bin/$(basename "$tool")" ] || die "$(basename "$tool") not installed"
done
[ -f "$WORK/prefix/share/man/man1/rtw-convert.1" ] || die "man1 not installed"
[ -f "$WORK/prefix/share/man/man5/rtw-stream.5" ] || die "man5 not installed"
[ -f "$WORK/prefix/include/rtw/stream/stream.hpp" ] || die "headers not installed"
mkdir consumer
cat > consumer/CMakeLists.txt <<'CM'
cmake_minimum_required(VERSION 3.20)
project(consumer CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(rtw REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE rtw::rtw)
CM
cat > consumer/main.cpp <<'CPP'
#include <iostream>
#include "rtw/stream/stream.hpp"
int main() {
  auto h = rtw::Header::make(2, rtw::Domain::space, 500);
  std::cout << h.frame_bytes() << " " << rtw::format_number(h.rate()) << "\n";
}
CPP
check cmake -S consumer -B consumer/build -DCMAKE_PREFIX_PATH="$WORK/prefix" -DCMAKE_BUILD_TYPE=Release
check cmake --build consumer/build
[ "$(consumer/build/consumer)" = "16 500" ] || die "consumer printed $(consumer/build/consumer)"
echo "install: ok"
