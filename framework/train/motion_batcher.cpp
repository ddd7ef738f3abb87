#include "framework/train/motion_batcher.h"

#include "framework/core/error.h"
#include "framework/core/seeding.h"
#include "framework/motion/humanml3d.h"

namespace effort {

std::pair<size_t, size_t> BatchPlan::shard(int rank, int world) const {
  const size_t n = items.size(), w = static_cast<size_t>(world), r = static_cast<size_t>(rank);
  return {n * r / w, n * (r + 1) / w};
}

int64_t BatchPlan::valid_frames() const {
  int64_t f = 0;
  for (const auto& w : windows) f += w.second;
  return f;
}

MotionBatcher::MotionBatcher(const Dataset& data, const Grouping& grouping, const EffortNormaliser& norm, int multiple,
                             int max_frames, uint64_t seed)
    : data_(data), grouping_(grouping), norm_(norm), multiple_(multiple), max_frames_(max_frames), seed_(seed) {
  if (data.size() == 0) throw Error("batcher: the dataset is empty");
}

BatchPlan MotionBatcher::plan(int batch_size, long step) const {
  std::mt19937_64 rng(mix_seed(seed_, static_cast<uint64_t>(step)));
  std::vector<size_t> items(batch_size);
  for (auto& i : items) i = rng() % data_.size();
  return draw(std::move(items), rng);
}

BatchPlan MotionBatcher::fixed_plan(int batch_size, uint64_t seed) const {
  std::mt19937_64 rng(seed);
  std::vector<size_t> items(batch_size);
  for (int i = 0; i < batch_size; ++i) items[i] = static_cast<size_t>(i) * data_.size() / batch_size;
  return draw(std::move(items), rng);
}

BatchPlan MotionBatcher::draw(std::vector<size_t> items, std::mt19937_64& rng) const {
  BatchPlan p;
  p.items = std::move(items);
  for (size_t i : p.items) {
    const MotionItem& m = data_.item(i);
    int len = std::min(m.frames(), max_frames_) / multiple_ * multiple_;
    if (len < multiple_)
      throw Error("batcher: motion '" + m.id + "' is shorter than " + std::to_string(multiple_) + " frames");
    int start = m.frames() > len ? static_cast<int>(rng() % static_cast<uint64_t>(m.frames() - len + 1)) : 0;
    p.windows.push_back({start, len});
    p.longest = std::max(p.longest, len);
  }
  for (size_t i : p.items) p.captions.push_back(rng() % data_.item(i).captions.size());
  return p;
}

Batch MotionBatcher::make(const BatchPlan& p, size_t begin, size_t end) const {
  const int64_t dim = hml::kFeatureDim;
  const NdArray& mean = data_.mean();
  const NdArray& stdv = data_.std();
  Batch b;
  const int64_t n = static_cast<int64_t>(end - begin);
  b.total_rows = static_cast<int64_t>(p.size());
  b.total_frames = p.valid_frames();
  b.features = torch::zeros({n, p.longest, dim});
  b.mask = torch::zeros({n, p.longest}, torch::kBool);
  b.effort = torch::zeros({n, static_cast<int64_t>(grouping_.groups.size()), 2});
  auto fa = b.features.accessor<float, 3>();
  auto ea = b.effort.accessor<float, 3>();
  for (int64_t k = 0; k < n; ++k) {
    const size_t row = begin + static_cast<size_t>(k);
    const MotionItem& m = data_.item(p.items[row]);
    auto [start, len] = p.windows[row];
    NdArray w;
    w.shape = {static_cast<size_t>(len), static_cast<size_t>(dim)};
    w.data.assign(m.features.data.begin() + static_cast<long>(start) * dim,
                  m.features.data.begin() + static_cast<long>(start + len) * dim);
    for (int t = 0; t < len; ++t)
      for (int64_t d = 0; d < dim; ++d)
        fa[k][t][d] = static_cast<float>((w.data[t * dim + d] - mean.data[d]) / stdv.data[d]);
    b.mask[k].narrow(0, 0, len).fill_(true);
    b.captions.push_back(m.captions[p.captions[row]].text);
    b.ids.push_back(m.id);
    b.lengths.push_back(len);
    if (grouping_.groups.empty()) continue;  // a batcher without effort (the evaluator's) recovers no joints
    auto rel = norm_.relative(compute_effort(hml::recover_from_ric(w), grouping_));
    for (size_t g = 0; g < grouping_.groups.size(); ++g) {
      ea[k][static_cast<int64_t>(g)][0] = rel[g].peak;
      ea[k][static_cast<int64_t>(g)][1] = rel[g].collective;
    }
  }
  return b;
}

}  // namespace effort
