// Appending values to a byte string in little-endian order, the byte order of the binary PLY,
// STL and .npy files the engine writes. Internal to core.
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

}  // namespace geodesic
