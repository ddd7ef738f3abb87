#include "framework/eval/evaluator_run.h"
#include "framework/run/checkpoint_store.h"

#include <filesystem>

#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/core/schema.h"
#include "framework/model/text_motion_evaluator.h"
#include "framework/motion/humanml3d.h"

namespace fs = std::filesystem;

namespace effort {

namespace {

void append_rows(const torch::Tensor& emb, Embeddings& out) {
  auto c = emb.contiguous();
  auto a = c.accessor<float, 2>();
  for (int64_t i = 0; i < c.size(0); ++i) {
    std::vector<float> row(static_cast<size_t>(c.size(1)));
    for (int64_t k = 0; k < c.size(1); ++k) row[static_cast<size_t>(k)] = a[i][k];
    out.push_back(std::move(row));
  }
}

}  // namespace

EvaluatorRun::EvaluatorRun(const std::string& dir) : dir_(dir) {
  for (const char* f : {"config.yaml", "Mean.npy", "Std.npy"})
    if (!fs::exists(dir + "/" + f))
      throw Error(ErrorCode::kNotFound, dir + "/" + f,
                  "not a trained evaluator folder (missing file; train one with `effort train-evaluator`)");
  cfg_ = Config::load(dir + "/config.yaml");
  validate_experiment(cfg_);
  model_ = Registry<TextMotionEvaluator>::instance().create(ConfigNode(cfg_, "evaluator"));
  model_->load_extra(dir);
  CheckpointStore::load_weights(dir + "/evaluator", *model_);
  model_->eval();
  mean_ = read_npy(dir + "/Mean.npy");
  std_ = read_npy(dir + "/Std.npy");
  for (const NdArray* a : {&mean_, &std_})
    if (a->shape.size() != 1 || a->shape[0] != static_cast<size_t>(hml::kFeatureDim))
      throw Error(ErrorCode::kInvalidArgument, dir + "/Mean.npy|Std.npy",
                  "must have shape (263,), got " + a->shape_str());
}

EvaluatorRun::~EvaluatorRun() = default;

bool EvaluatorRun::finished(const std::string& dir) { return fs::exists(dir + "/evaluator.json"); }

int EvaluatorRun::frame_multiple() const { return model_->frame_multiple(); }

Embeddings EvaluatorRun::embed_motions(const std::vector<const NdArray*>& features, int batch) {
  Embeddings out;
  torch::NoGradGuard ng;
  const int64_t dim = hml::kFeatureDim;
  for (size_t b = 0; b < features.size(); b += static_cast<size_t>(batch)) {
    const size_t e = std::min(features.size(), b + static_cast<size_t>(batch));
    int longest = 0;
    std::vector<int> lengths;
    for (size_t i = b; i < e; ++i) {
      hml::check_features(*features[i], "evaluator input");
      lengths.push_back(static_cast<int>(features[i]->shape[0]));
      longest = std::max(longest, lengths.back());
    }
    auto x = torch::zeros({static_cast<int64_t>(e - b), longest, dim});
    auto xa = x.accessor<float, 3>();
    for (size_t i = b; i < e; ++i) {
      const NdArray& f = *features[i];
      for (int t = 0; t < lengths[i - b]; ++t)
        for (int64_t d = 0; d < dim; ++d)
          xa[static_cast<int64_t>(i - b)][t][d] =
              static_cast<float>((f.data[static_cast<size_t>(t * dim + d)] - mean_.data[d]) / std_.data[d]);
    }
    append_rows(model_->embed_motion(x, lengths), out);
  }
  return out;
}

Embeddings EvaluatorRun::embed_texts(const std::vector<std::string>& captions, int batch) {
  Embeddings out;
  torch::NoGradGuard ng;
  for (size_t b = 0; b < captions.size(); b += static_cast<size_t>(batch)) {
    const size_t e = std::min(captions.size(), b + static_cast<size_t>(batch));
    append_rows(model_->embed_text(std::vector<std::string>(captions.begin() + static_cast<long>(b),
                                                            captions.begin() + static_cast<long>(e))),
                out);
  }
  return out;
}

}  // namespace effort
