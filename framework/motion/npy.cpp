#include "framework/motion/npy.h"

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/strings.h"

namespace effort {

namespace {
// Refuse arrays beyond this many elements (8 GiB of float32) instead of trying to allocate them.
constexpr size_t kMaxElements = size_t(1) << 31;
}  // namespace

size_t NdArray::size() const {
  size_t n = 1;
  for (size_t d : shape) n *= d;
  return n;
}

std::string NdArray::shape_str() const {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  if (shape.size() == 1) s += ",";
  return s + ")";
}

void NdArray::require_finite(const std::string& what) const {
  for (size_t i = 0; i < data.size(); ++i)
    if (!std::isfinite(data[i])) {
      throw Error(what + ": value " + std::to_string(i) + " (flat index) is " +
                  (std::isnan(data[i]) ? "NaN" : "infinite") + "; motion data must be finite");
    }
}

NdArray read_npy(const std::string& path) { return parse_npy(read_file(path), path); }

namespace {

std::string dict_value(const std::string& header, const std::string& key, const std::string& name) {
  auto k = header.find("'" + key + "'");
  if (k == std::string::npos) throw Error(name + ": .npy header has no '" + key + "' entry");
  auto colon = header.find(':', k);
  if (colon == std::string::npos) throw Error(name + ": malformed .npy header near '" + key + "'");
  size_t start = colon + 1;
  while (start < header.size() && header[start] == ' ') ++start;
  if (start >= header.size()) throw Error(name + ": malformed .npy header near '" + key + "'");
  if (header[start] == '(') {
    auto end = header.find(')', start);
    if (end == std::string::npos) throw Error(name + ": malformed shape in .npy header");
    return header.substr(start, end - start + 1);
  }
  auto end = header.find_first_of(",}", start);
  if (end == std::string::npos) throw Error(name + ": malformed .npy header near '" + key + "'");
  return trim(header.substr(start, end - start));
}

}  // namespace

NdArray parse_npy(const std::string& bytes, const std::string& name) {
  if (bytes.size() < 10 || std::memcmp(bytes.data(), "\x93NUMPY", 6) != 0)
    throw Error(name + ": not a .npy file (missing the \\x93NUMPY magic)");
  int major = static_cast<unsigned char>(bytes[6]);
  size_t header_len, header_start;
  if (major == 1) {
    header_len = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw Error(name + ": truncated .npy header");
    header_len = 0;
    for (int i = 0; i < 4; ++i) header_len |= size_t(static_cast<unsigned char>(bytes[8 + i])) << (8 * i);
    header_start = 12;
  } else {
    throw Error(name + ": unsupported .npy format version " + std::to_string(major) + " (supported: 1, 2, 3)");
  }
  if (header_start + header_len > bytes.size()) throw Error(name + ": truncated .npy header");
  std::string header = bytes.substr(header_start, header_len);

  std::string descr = dict_value(header, "descr", name);
  if (descr.size() >= 2 && (descr.front() == '\'' || descr.front() == '"')) descr = descr.substr(1, descr.size() - 2);
  size_t item;
  bool is64;
  if (descr == "<f4" || descr == "|f4" || descr == "=f4") {
    item = 4;
    is64 = false;
  } else if (descr == "<f8" || descr == "|f8" || descr == "=f8") {
    item = 8;
    is64 = true;
  } else
    throw Error(name + ": unsupported dtype '" + descr +
                "' (supported: little-endian float32 '<f4' and float64 '<f8')");

  std::string fortran = dict_value(header, "fortran_order", name);
  if (fortran == "True") throw Error(name + ": Fortran-order arrays are not supported; save with C order");
  if (fortran != "False") throw Error(name + ": malformed fortran_order '" + fortran + "' in .npy header");

  std::string shape_text = dict_value(header, "shape", name);
  NdArray a;
  std::string inner = shape_text.substr(1, shape_text.size() - 2);
  for (const auto& part : split(inner, ',')) {
    std::string p = trim(part);
    if (p.empty()) continue;
    long d;
    try {
      d = parse_long(p, name + ": shape");
    } catch (const Error&) {
      throw Error(name + ": malformed shape " + shape_text + " in .npy header");
    }
    if (d < 0) throw Error(name + ": negative dimension in shape " + shape_text);
    a.shape.push_back(static_cast<size_t>(d));
  }
  size_t n = 1;
  for (size_t d : a.shape) {
    if (d != 0 && n > kMaxElements / d) throw Error(name + ": shape " + shape_text + " is too large");
    n *= d;
  }
  if (n > kMaxElements) throw Error(name + ": shape " + shape_text + " is too large");
  size_t data_start = header_start + header_len;
  size_t need = n * item;
  if (bytes.size() - data_start < need)
    throw Error(name + ": truncated data: shape " + shape_text + " needs " + std::to_string(need) +
                " bytes, file has " + std::to_string(bytes.size() - data_start));
  if (bytes.size() - data_start > need)
    throw Error(name + ": " + std::to_string(bytes.size() - data_start - need) + " unexpected bytes after the data");
  a.data.resize(n);
  const char* p = bytes.data() + data_start;
  for (size_t i = 0; i < n; ++i) {
    if (is64) {
      double v;
      std::memcpy(&v, p + 8 * i, 8);
      a.data[i] = v;
    } else {
      float v;
      std::memcpy(&v, p + 4 * i, 4);
      a.data[i] = v;
    }
  }
  return a;
}

std::string serialize_npy(const NdArray& a, NpyDtype dtype) {
  if (a.size() != a.data.size())
    throw Error(
        ErrorCode::kInternal, "",
        "serialize_npy: shape " + a.shape_str() + " does not match " + std::to_string(a.data.size()) + " values");
  std::string header = "{'descr': '";
  header += dtype == NpyDtype::kFloat32 ? "<f4" : "<f8";
  header += "', 'fortran_order': False, 'shape': " + a.shape_str() + ", }";
  size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += static_cast<char>(header.size() & 0xff);
  out += static_cast<char>((header.size() >> 8) & 0xff);
  out += header;
  size_t item = dtype == NpyDtype::kFloat32 ? 4 : 8;
  size_t start = out.size();
  out.resize(start + a.data.size() * item);
  for (size_t i = 0; i < a.data.size(); ++i) {
    if (dtype == NpyDtype::kFloat32) {
      float v = static_cast<float>(a.data[i]);
      std::memcpy(&out[start + 4 * i], &v, 4);
    } else {
      double v = a.data[i];
      std::memcpy(&out[start + 8 * i], &v, 8);
    }
  }
  return out;
}

void write_npy(const std::string& path, const NdArray& a, NpyDtype dtype) {
  write_file_atomic(path, serialize_npy(a, dtype));
}

}  // namespace effort
