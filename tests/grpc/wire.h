#pragma once
// What the service tests share on the wire: comparing two motions, and a raw loopback connection
// for requests no client library would send.
#include <gtest/gtest.h>

#include <google/protobuf/util/json_util.h>

#include <string>

#include "effort/v1/motion.pb.h"

namespace effort::test {

/// A message from its proto3 JSON (a parse failure is a test failure).
template <class M>
M from_json(const std::string& json) {
  M m;
  auto st = google::protobuf::util::JsonStringToMessage(json, &m);
  EXPECT_TRUE(st.ok()) << st.message() << "\n" << json.substr(0, 300);
  return m;
}

/// The largest difference between two motions' positions (a count that differs is a test failure).
double max_abs_difference(const v1::Motion& a, const v1::Motion& b);

/// A connection to 127.0.0.1:`port` that has sent `request` as it is (its receives time out after
/// `timeout_s`); -1 where it could not.
int send_to_loopback(int port, const std::string& request, int timeout_s = 10);

/// Appends what `fd` receives to `got` until `until` is in it, the peer closes or a receive times out.
void read_until(int fd, const std::string& until, std::string* got);

}  // namespace effort::test
