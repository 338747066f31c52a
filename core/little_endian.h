// Values to and from bytes in little-endian order, the byte order of the binary PLY, STL and
// .npy files the engine writes and of the service's packed distance values.
#pragma once

#include <algorithm>
#include <bit>
#include <cstring>
#include <string>

namespace geodesic {

template <typename T>
void AppendLittleEndian(std::string& out, T value) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(bytes, bytes + sizeof(T));
  out.append(reinterpret_cast<const char*>(bytes), sizeof(T));
}

// Reads a T from sizeof(T) little-endian bytes.
template <typename T>
T LoadLittleEndian(const char* data) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, data, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(bytes, bytes + sizeof(T));
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

}  // namespace geodesic
