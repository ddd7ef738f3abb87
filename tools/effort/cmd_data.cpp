// effort data prepare | info: build and inspect HumanML3D-layout datasets.
#include <cstdio>

#include "framework/core/config.h"
#include "framework/core/log.h"
#include "framework/core/registry.h"
#include "framework/core/schema.h"
#include "framework/core/shared_data.h"
#include "framework/core/strings.h"
#include "framework/data/dataset.h"
#include "framework/data/prepare.h"
#include "tools/effort/command.h"

namespace effort::cli {
namespace {

int run_prepare(const std::vector<std::string>& argv) {
  Args args(argv,
            {"source", "out", "preset", "seed", "threads", "grouping", "min-frames", "max-frames", "still-copies",
             "still-regions", "warp-copies", "warp-regions", "compositional-share"},
            {"no-augment"}, "data prepare");
  PrepareOptions o;
  o.source = args.get("source", shared_data_dir() + "/data/bandai-namco");
  o.out = args.get("out", "data/bandai");
  o.preset = args.get("preset", "bandai");
  o.grouping = args.get("grouping", o.grouping);
  o.seed = static_cast<uint64_t>(parse_long(args.get("seed", "1234"), "--seed"));
  o.threads = static_cast<int>(parse_long(args.get("threads", "2"), "--threads"));
  o.min_frames = static_cast<int>(parse_long(args.get("min-frames", "40"), "--min-frames"));
  o.max_frames = static_cast<int>(parse_long(args.get("max-frames", "196"), "--max-frames"));
  if (o.threads < 1 || o.threads > 64)
    throw Error(ErrorCode::kInvalidArgument, "data prepare", "--threads must be in [1, 64]");
  o.augment = !args.has("no-augment");
  o.still_copies = static_cast<int>(parse_long(args.get("still-copies", "2"), "--still-copies"));
  if (args.has("still-regions")) o.still_regions = split(args.get("still-regions"), ',');
  o.warp_copies = args.integer("warp-copies", o.warp_copies, 0, 2);
  if (args.has("warp-regions")) o.warp_regions = split(args.get("warp-regions"), ',');
  if (args.has("compositional-share")) {
    o.compositional_share = parse_double(args.get("compositional-share"), "--compositional-share");
    if (!(o.compositional_share >= 0 && o.compositional_share <= 0.5))
      throw Error(ErrorCode::kInvalidArgument, "--compositional-share",
                  "must be in [0, 0.5], got " + args.get("compositional-share"));
  }
  log::info("preparing ", o.source, " -> ", o.out, " (preset ", o.preset, ", ", o.augment ? "with" : "without",
            " speed augmentation and held-still copies",
            o.augment && o.warp_copies ? ", " + std::to_string(o.warp_copies) + " region-warped copies a clip"
                                       : std::string(),
            ")");
  PrepareSummary s = prepare_dataset(o);
  std::printf("%s", s.to_text().c_str());
  for (const auto& ex : s.skipped_examples) log::debug("skipped: ", ex);
  return 0;
}

int run_info(const std::vector<std::string>& argv) {
  Args args(argv, {"root", "split"}, {}, "data info");
  Config c;
  if (!args.positional().empty()) c = Config::load(args.positional()[0]);
  if (args.has("root")) c.apply_override("data.root=" + args.get("root"));
  if (args.has("split")) c.apply_override("data.split=" + args.get("split"));
  validate_experiment(c);
  auto ds = Registry<Dataset>::instance().create(ConfigNode(c, "data"));
  std::printf("%s\n", ds->describe().c_str());
  long frames = 0;
  for (size_t i = 0; i < ds->size(); ++i) frames += ds->item(i).frames();
  std::printf("frames %ld (%.1f minutes at 20 fps); first: %s \"%s\"\n", frames, frames / 20.0 / 60.0,
              ds->item(0).id.c_str(), ds->item(0).captions[0].text.c_str());
  return 0;
}

}  // namespace
EFFORT_COMMAND("data prepare",
               "mocap (BVH archives or folder) -> HumanML3D layout at 20 fps with captions, splits, stats",
               "effort data prepare --source ../shared/data/bandai-namco --out data/bandai [--preset bandai] "
               "[--no-augment] [--still-copies 2] [--still-regions left_upper,right_upper] [--warp-copies 0..2] "
               "[--warp-regions root,left_lower,...] [--compositional-share 0.05] [--threads 2] [--seed 1234]\n\n"
               "  Splits train / val / test (80 / 15 / 5 % of the clips, stratified by content) and comp: whole\n"
               "  (content, style) pairs, --compositional-share of the clips, that no other split holds, so that\n"
               "  text faithfulness can be measured on combinations never trained on (0: no comp split).",
               run_prepare);
EFFORT_COMMAND("data info", "load a dataset through its plugin and summarise it",
               "effort data info [EXP.yaml] [--root DIR] [--split train|val|test|comp|all]", run_info);
}  // namespace effort::cli
