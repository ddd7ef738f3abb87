#pragma once
// NumPy .npy files: float32/float64, C order, format versions 1, 2 and 3. Anything else is
// refused with a message naming the file and what is wrong.
#include <cstddef>
#include <string>
#include <vector>

#include "framework/core/file_io.h"  // read_file and write_file_atomic, which every .npy user needs

namespace effort {

/// A dense C-order array; values are held as double whatever the file's dtype.
struct NdArray {
  std::vector<size_t> shape;
  std::vector<double> data;

  size_t size() const;
  size_t dim(size_t i) const { return shape.at(i); }
  std::string shape_str() const;
  /// Throws naming `what` unless every value is finite.
  void require_finite(const std::string& what) const;
};

enum class NpyDtype { kFloat32, kFloat64 };

NdArray read_npy(const std::string& path);
/// Parses .npy bytes; `name` is used in error messages.
NdArray parse_npy(const std::string& bytes, const std::string& name);
/// Writes atomically (a temporary file renamed into place).
void write_npy(const std::string& path, const NdArray& array, NpyDtype dtype = NpyDtype::kFloat32);
std::string serialize_npy(const NdArray& array, NpyDtype dtype = NpyDtype::kFloat32);

}  // namespace effort
