// SPDX-License-Identifier: BSD-3-Clause
// Flat byte strings of trivially copyable values, vectors, strings and contiguous host Views, for
// state that one MPI rank sends another (a rank's local mesh, a checkpoint's scalar entries).
// Both ends run the same binary, so values travel in native representation.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "core/error.hpp"

namespace granflow {

struct ByteWriter {
  std::string out;
  template <class T>
  void raw(const T& v) {
    static_assert(std::is_trivially_copyable<T>::value, "ByteWriter::raw: trivially copyable values");
    out.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable<T>::value, "ByteWriter::vec: trivially copyable values");
    raw(static_cast<std::uint64_t>(v.size()));
    if (!v.empty()) out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void str(const std::string& s) {
    raw(static_cast<std::uint64_t>(s.size()));
    out.append(s);
  }
  template <class V>
  void view(const V& v) {  // host View, contiguous; the reader knows its extents
    out.append(reinterpret_cast<const char*>(v.data()), v.span() * sizeof(typename V::value_type));
  }
  // The symmetric form (ByteReader has the same): one visit(ar, x) function packs and unpacks.
  static constexpr bool reading = false;
  template <class T>
  void io(T& v) { raw(v); }
  template <class T>
  void io(std::vector<T>& v) { vec(v); }
  void io(std::string& s) { str(s); }
  template <class V>
  void io_view(const V& v) { view(v); }
};

struct ByteReader {
  const std::string& in;
  const char* what;  // names the payload in the error for a short or corrupt string
  std::size_t p = 0;
  void take(void* dst, std::size_t n) {
    if (p + n > in.size()) throw Error(std::string(what) + ": truncated");
    if (n > 0) std::memcpy(dst, in.data() + p, n);
    p += n;
  }
  template <class T>
  T raw() {
    T v;
    take(&v, sizeof(T));
    return v;
  }
  template <class T>
  std::vector<T> vec() {
    const auto n = static_cast<std::size_t>(raw<std::uint64_t>());
    if (n > (in.size() - p) / sizeof(T)) throw Error(std::string(what) + ": truncated");
    std::vector<T> v(n);
    take(v.data(), n * sizeof(T));
    return v;
  }
  std::string str() {
    const auto n = static_cast<std::size_t>(raw<std::uint64_t>());
    if (n > in.size() - p) throw Error(std::string(what) + ": truncated");
    std::string s(n, '\0');
    take(s.data(), n);
    return s;
  }
  template <class V>
  void view(const V& v) {
    take(v.data(), v.span() * sizeof(typename V::value_type));
  }
  bool done() const { return p == in.size(); }
  static constexpr bool reading = true;
  template <class T>
  void io(T& v) { v = raw<T>(); }
  template <class T>
  void io(std::vector<T>& v) { v = vec<T>(); }
  void io(std::string& s) { s = str(); }
  template <class V>
  void io_view(const V& v) { view(v); }
};

}  // namespace granflow
