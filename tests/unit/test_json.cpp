// The JSON writer (rtw/io/json.hpp): the exact text of objects, arrays and values, checked
// against hand-written JSON.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "rtw/io/json.hpp"

using namespace rtw;

TEST(Json, ValuesAreSpelledOneWay) {
  EXPECT_EQ(json::value(0.5), "0.5");
  EXPECT_EQ(json::value(std::nan("")), "null");
  EXPECT_EQ(json::value(-INFINITY), "null");
  EXPECT_EQ(json::value(true), "true");
  EXPECT_EQ(json::value(false), "false");
  // Integers exactly, however large (a double would round 2^53 + 1).
  EXPECT_EQ(json::value(std::int64_t{9007199254740993}), "9007199254740993");
  EXPECT_EQ(json::value(std::size_t{3}), "3");
  EXPECT_EQ(json::value("a\"b\n"), "\"a\\\"b\\n\"");
  EXPECT_EQ(json::value(std::string("x")), "\"x\"");
}

TEST(Json, ObjectsAndArraysNest) {
  EXPECT_EQ(json::Object().str(), "{}");
  EXPECT_EQ(json::Array().str(), "[]");
  const auto inner = json::Array().add(1).add(2.5).add("s");
  const auto o =
      json::Object().add("a", inner).add("b", json::Object().add("c", false)).add("d", 7);
  EXPECT_EQ(o.str(), "{\"a\": [1, 2.5, \"s\"], \"b\": {\"c\": false}, \"d\": 7}");
  EXPECT_EQ(json::Array().add(json::Array()).add(json::Object()).str(), "[[], {}]");
  EXPECT_EQ(json::Object().raw("k", "[1]").str(), "{\"k\": [1]}");
}
