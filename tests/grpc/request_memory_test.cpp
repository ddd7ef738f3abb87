// The server's memory estimate of a request, and what the host does with it: the estimate is the
// tensor memory a request of another length really takes (measured by the same counting), a
// request over the limit is refused with both figures before it queues, and a batch is filled
// only as far as the limit.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <future>
#include <thread>
#include <vector>

#include "framework/model/tensor_memory.h"
#include "framework/sampling/run_sampler.h"
#include "services/motion_host.h"
#include "services/request_memory.h"
#include "tests/grpc/tiny_run.h"

namespace effort {
namespace {

TEST(TensorMemory, ThePeakIsTheMostBytesLiveAtOnce) {
  const int64_t peak = peak_tensor_bytes([] {
    auto a = torch::empty({1000}, torch::kFloat);  // 4,000 bytes
    auto b = torch::empty({2000}, torch::kFloat);  // 8,000: 12,000 live
    a = torch::Tensor();
    auto c = torch::empty({500}, torch::kFloat);  // 10,000 live
  });
  EXPECT_EQ(peak, 12000);
  // Tensors made inside and freed after the measurement go back to the allocator they came from.
  torch::Tensor kept;
  EXPECT_EQ(peak_tensor_bytes([&] { kept = torch::ones({256}, torch::kDouble); }), 2048);
  EXPECT_EQ(kept.sum().item<double>(), 256);
  kept = torch::Tensor();
  EXPECT_EQ(peak_tensor_bytes([] {}), 0);
}

SampleRequest request_of(const RunSampler& s, int frames, bool term) {
  EffortRequest q;
  q.prompt = "a person walks";
  q.frames = frames;
  q.steps = 3;
  if (term) {
    q.effort_term = 1;
    q.regions.push_back({"left_upper", RegionTarget{1.5, {}, {}}});
  }
  return resolve_request(q, s.limits(), s.normaliser());
}

// The line measured on two probe lengths predicts a third, longer request within a quarter, with
// and without the term; the term costs more per frame.
TEST(RequestMemory, TheEstimateIsWhatARequestOfAnotherLengthTakes) {
  RunSampler sampler(test::tiny_served_run());
  const RequestMemory m = RequestMemory::measure(sampler);
  EXPECT_GT(m.term().per_frame, m.plain().per_frame);
  for (bool term : {false, true}) {
    const SampleRequest r = request_of(sampler, sampler.limits().max_frames, term);
    ASSERT_EQ(RequestMemory::uses_term(r), term);
    const double real = static_cast<double>(peak_tensor_bytes([&] { sampler.generate_batch({r}); }));
    const double estimate = static_cast<double>(m.bytes(r));
    EXPECT_GT(real, 0);
    EXPECT_NEAR(estimate / real, 1.0, 0.25)
        << (term ? "with" : "without") << " the term: estimate " << estimate << " bytes, measured " << real;
  }
}

TEST(RequestMemory, ARequestOverTheLimitIsRefusedAndABatchStopsAtIt) {
  HostOptions o;
  o.max_batch = 2;
  o.max_queue_delay_ms = 5000;  // the two requests below always meet in the queue (a full batch goes at once)
  MotionHost probe(test::tiny_served_run(), o);
  const SampleRequest one = request_of(probe.sampler(), 64, false);
  const int64_t need = probe.memory().bytes(one);
  EXPECT_EQ(probe.memory_limit_bytes(), static_cast<int64_t>(sysconf(_SC_PHYS_PAGES)) * sysconf(_SC_PAGESIZE) / 2);

  // Room for one such request, not two.
  o.max_memory_mb = 1.5 * static_cast<double>(need) / 1e6;
  MotionHost host(test::tiny_served_run(), o);
  SampleRequest longer = one;
  longer.frames = 128;  // about twice the memory: over the limit alone
  ASSERT_GT(host.memory().bytes(longer), host.memory_limit_bytes());
  try {
    host.generate(longer);
    ADD_FAILURE() << "a request over the limit was sampled";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kResourceExhausted);
    EXPECT_NE(std::string(e.what()).find("serve --max-memory"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("128 frames"), std::string::npos) << e.what();
  }
  EXPECT_EQ(host.steps_computed(), 0);
  EXPECT_EQ(host.inflight(), 0);

  // Two that fit alone but not together are sampled one batch each; without the limit, together.
  auto both = [](MotionHost& h, const SampleRequest& r) {
    SampleRequest second = r;
    second.seed = 7;
    auto a = std::async(std::launch::async, [&] { return h.generate(r); });
    auto b = std::async(std::launch::async, [&] { return h.generate(second); });
    return std::vector<int>{a.get().batch_size, b.get().batch_size};
  };
  EXPECT_EQ(both(host, one), (std::vector<int>{1, 1}));
  EXPECT_EQ(both(probe, one), (std::vector<int>{2, 2}));
}

}  // namespace
}  // namespace effort
