#include "framework/eval/evaluator_report.h"

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/strings.h"
#include "framework/data/dataset.h"
#include "framework/data/prepare.h"
#include "framework/eval/evaluator_run.h"
#include "framework/eval/evaluator_scoring.h"

namespace effort {

void write_evaluator_report(const Config& cfg, const std::string& run_dir, long steps, double best_val) {
  const uint64_t seed = static_cast<uint64_t>(cfg.at("seed").as<long>());
  const int max_frames = static_cast<int>(cfg.at("data.max_frames").as<long>());
  auto split_of = [&](const std::string& split) { return open_split(cfg, split, "train-evaluator"); };
  // The report on real test clips, from the weights a user of the run gets.
  EvaluatorRun run(run_dir);
  const auto labels = read_index_labels(cfg.at("data.root").as<std::string>());
  const int min_frames = static_cast<int>(cfg.at("data.min_frames").as<long>());
  std::unique_ptr<Dataset> test;
  std::vector<ScoringClip> clips;
  try {
    test = split_of("test");
    clips = scoring_clips(*test, labels, run.frame_multiple(), min_frames, max_frames);
  } catch (const Error& e) {
    log::warn("no test split (", e.what(), ")");
  }
  std::string split = "test";
  if (clips.size() < 2) {
    log::warn("fewer than 2 usable test clips: the report is on the training clips, which the evaluator has seen");
    test = split_of(split = "train");
    clips = scoring_clips(*test, labels, run.frame_multiple(), min_frames, max_frames);
  }
  QualityOptions qo;
  qo.seed = seed;
  qo.batch = r_precision_batch(clips);
  RealScoring real = score_real_clips(run, std::move(clips), 20, qo);
  // Written last: its presence says the evaluator finished.
  write_json_file(run_dir + "/evaluator.json", {{"split", test->describe()},
                                                {"r_precision_batch", qo.batch},
                                                {"steps", steps},
                                                {"best_val", json_number(best_val)},
                                                {"clips", real.clips.size()},
                                                {"retrieval",
                                                 {{"labelled", real.retrieval.labelled},
                                                  {"content_pct", json_number(real.retrieval.content_pct)},
                                                  {"style_pct", json_number(real.retrieval.style_pct)},
                                                  {"both_pct", json_number(real.retrieval.both_pct)},
                                                  {"candidates", real.retrieval.candidates}}},
                                                {"real", real.row.to_json()}});
  log::info("evaluator on ", real.clips.size(), " real ", split, " clips: R-precision top-1 ",
            fixed(real.row.top1.mean, 3), ", top-3 ", fixed(real.row.top3.mean, 3), " (chance ",
            fixed(1.0 / qo.batch, 3), " and ", fixed(3.0 / qo.batch, 3), "), FID of bootstrap resamples ",
            fixed(real.row.fid_resampled.mean, 4));
  if (real.retrieval.labelled)
    log::info("nearest of ", real.retrieval.candidates, " captions: content ", fixed(real.retrieval.content_pct, 1),
              " %, style ", fixed(real.retrieval.style_pct, 1), " %, both ", fixed(real.retrieval.both_pct, 1), " %");
  log::info("evaluator written to ", run_dir);
}

}  // namespace effort
