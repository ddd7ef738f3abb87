#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "framework/core/error.h"
#include "framework/motion/npy.h"
#include "tests/test_support.h"

namespace effort {
namespace {

NdArray sample() {
  NdArray a;
  a.shape = {2, 3};
  a.data = {1, -2.5, 3, 4e-3, 5, 6};
  return a;
}

TEST(Npy, RoundTripFloat32AndFloat64) {
  test::TempDir d;
  for (auto dt : {NpyDtype::kFloat32, NpyDtype::kFloat64}) {
    write_npy(d / "a.npy", sample(), dt);
    NdArray b = read_npy(d / "a.npy");
    EXPECT_EQ(b.shape, sample().shape);
    for (size_t i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(b.data[i], sample().data[i]);
  }
}

TEST(Npy, ReadsNumpyWrittenSample) {
  NdArray m = read_npy(test::hml_sample() + "/Mean.npy");
  ASSERT_EQ(m.shape, std::vector<size_t>{263});
  NdArray j = read_npy(test::hml_sample() + "/new_joints/012314.npy");
  ASSERT_EQ(j.shape, (std::vector<size_t>{170, 22, 3}));
}

TEST(Npy, ReadsVersion2Headers) {
  std::string v1 = serialize_npy(sample());
  size_t hlen = static_cast<unsigned char>(v1[8]) | (static_cast<unsigned char>(v1[9]) << 8);
  std::string v2 = std::string("\x93NUMPY\x02\x00", 8);
  uint32_t l = static_cast<uint32_t>(hlen);
  v2.append(reinterpret_cast<const char*>(&l), 4);
  v2 += v1.substr(10);
  NdArray b = parse_npy(v2, "v2.npy");
  EXPECT_EQ(b.shape, sample().shape);
  EXPECT_FLOAT_EQ(b.data[1], -2.5f);
}

std::string with_header(const std::string& dict, size_t data_bytes) {
  std::string h = dict;
  while ((10 + h.size() + 1) % 64) h += ' ';
  h += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += static_cast<char>(h.size() & 0xff);
  out += static_cast<char>(h.size() >> 8);
  return out + h + std::string(data_bytes, '\0');
}

void expect_error(const std::string& bytes, const std::string& fragment) {
  try {
    parse_npy(bytes, "x.npy");
    FAIL() << "no error for " << fragment;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("x.npy"), std::string::npos) << e.what();
  }
}

TEST(Npy, BadInputsGetClearErrors) {
  expect_error("hello world", "not a .npy file");
  expect_error(with_header("{'descr': '<i8', 'fortran_order': False, 'shape': (2,), }", 16), "unsupported dtype '<i8'");
  expect_error(with_header("{'descr': '>f4', 'fortran_order': False, 'shape': (2,), }", 8), "unsupported dtype '>f4'");
  expect_error(with_header("{'descr': '<f4', 'fortran_order': True, 'shape': (2,), }", 8), "Fortran-order");
  expect_error(with_header("{'descr': '<f4', 'fortran_order': False, 'shape': (4,), }", 8), "truncated data");
  expect_error(with_header("{'descr': '<f4', 'fortran_order': False, 'shape': (100000000000, 100000000000), }", 8),
               "too large");
  expect_error(with_header("{'descr': '<f4', 'fortran_order': False, 'shape': (x,), }", 8), "malformed shape");
  std::string v = serialize_npy(sample());
  v[6] = 9;
  expect_error(v, "unsupported .npy format version 9");
  EXPECT_THROW(read_npy("/nonexistent/file.npy"), Error);
}

TEST(Npy, NonFiniteValuesAreRefusedWhereMotionIsExpected) {
  NdArray a = sample();
  a.data[4] = std::nan("");
  EXPECT_THROW(a.require_finite("m.npy"), Error);
}

}  // namespace
}  // namespace effort
