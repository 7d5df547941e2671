// Just enough JSON output for reports: quoted strings, numbers (non-finite as null) and a small
// writer of objects and arrays, so that every JSON the tools write is spelled one way
// (`{"key": value, ...}`, `[a, b]`).
#pragma once

#include <concepts>
#include <string>
#include <string_view>

namespace rtw::json {

std::string quote(std::string_view text);
std::string number(double v);

class Object;
class Array;

// The text of one value: numbers by number(), integers exactly, strings quoted.
inline std::string value(double v) {
  return number(v);
}
inline std::string value(bool v) {
  return v ? "true" : "false";
}
template <std::integral I>
requires(!std::same_as<I, bool>) std::string value(I v) {
  return std::to_string(v);
}
inline std::string value(std::string_view text) {
  return quote(text);
}
inline std::string value(const char* text) {
  return quote(text);
}
inline std::string value(const std::string& text) {
  return quote(text);
}
inline std::string value(const Object& o);
inline std::string value(const Array& a);

// An object, its members in the order added.
class Object {
 public:
  template <class T>
  Object& add(std::string_view key, const T& v) {
    return raw(key, value(v));
  }
  // A member whose value is JSON text already.
  Object& raw(std::string_view key, std::string_view text) {
    if (!body_.empty()) body_ += ", ";
    body_ += quote(key);
    body_ += ": ";
    body_ += text;
    return *this;
  }
  std::string str() const { return "{" + body_ + "}"; }

 private:
  std::string body_;
};

// An array, its elements in the order added.
class Array {
 public:
  template <class T>
  Array& add(const T& v) {
    return raw(value(v));
  }
  Array& raw(std::string_view text) {
    if (!body_.empty()) body_ += ", ";
    body_ += text;
    return *this;
  }
  std::string str() const { return "[" + body_ + "]"; }

 private:
  std::string body_;
};

inline std::string value(const Object& o) {
  return o.str();
}
inline std::string value(const Array& a) {
  return a.str();
}

}  // namespace rtw::json
