// effort eval NAME (every protocol's command, from its registration: framework/eval/protocol_command.h)
// effort eval report --sweep DIR [--json] | --compare A,B,...
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/shared_data.h"
#include "framework/core/strings.h"
#include "framework/data/clip_source.h"
#include "framework/data/prepare.h"
#include "framework/eval/calibrate_protocol.h"
#include "framework/eval/consistency_protocol.h"
#include "framework/eval/edit_protocol.h"
#include "framework/eval/effort_mae_protocol.h"
#include "framework/eval/modulation_protocol.h"
#include "framework/eval/protocol_command.h"
#include "framework/eval/protocol_registry.h"
#include "framework/eval/recipe_chart.h"
#include "framework/eval/recipe_comparison.h"
#include "framework/eval/report.h"
#include "framework/eval/selectivity_protocol.h"
#include "framework/eval/selectivity_reference.h"
#include "framework/eval/standard_protocol.h"
#include "framework/eval/trend_plot.h"
#include "framework/motion/npy.h"
#include "tools/effort/command.h"
#include "tools/effort/torch_threads.h"

namespace effort::cli {
namespace fs = std::filesystem;
namespace {

int run_report_cmd(const std::vector<std::string>& argv) {
  Args args(argv, {"sweep", "compare", "chart", "labels", "row", "terms"}, {"json"}, "eval report");
  if (args.has("compare") == args.has("sweep"))
    throw Error(ErrorCode::kInvalidArgument, "eval report", "name one of --sweep DIR or --compare A.json,B.json");
  for (const char* flag : {"terms", "chart", "labels", "row"})
    if (args.has("sweep") && args.has(flag))
      throw Error(ErrorCode::kInvalidArgument, std::string("--") + flag, "goes with --compare, not --sweep");
  if (args.has("compare")) {
    auto files = split(args.get("compare"), ',');
    RowSelection select;
    if (args.has("terms")) {
      // The term's cost: the row at one effort term against the row at another, of the same requests.
      const auto terms = split(args.get("terms"), ',');
      if (terms.size() != 2)
        throw Error(ErrorCode::kInvalidArgument, "--terms",
                    "expected A_TERM,B_TERM (e.g. 0,1); got '" + args.get("terms") + "'");
      select.by_term = true;
      select.a_term = parse_double(terms[0], "--terms");
      select.b_term = parse_double(terms[1], "--terms");
      if (files.size() == 1) {
        if (select.a_term == select.b_term)
          throw Error(ErrorCode::kInvalidArgument, "--terms",
                      "one result at the same term twice compares a row with itself: name two terms");
        files.push_back(files[0]);
      }
      if (files.size() != 2 || args.has("chart"))
        throw Error(ErrorCode::kInvalidArgument, "--terms",
                    "compares two rows of one result (--compare A.json) or of two (--compare A.json,B.json), "
                    "without --chart");
    }
    if (files.size() < 2 || (files.size() > 2 && args.has("json")))
      throw Error(ErrorCode::kInvalidArgument, "--compare",
                  "expected standard.json files of `eval standard --runs`, A,B (A,B,C,... for Markdown and "
                  "--chart; A alone with --terms); got '" +
                      args.get("compare") + "'");
    std::vector<Json> docs;
    for (const auto& f : files) docs.push_back(read_json_file(f));
    if (args.has("chart")) {
      std::vector<std::string> labels =
          args.has("labels") ? split(args.get("labels"), ',') : std::vector<std::string>{};
      if (!labels.empty() && labels.size() != files.size())
        throw Error(ErrorCode::kInvalidArgument, "--labels",
                    "one label per --compare file: " + std::to_string(files.size()) + " files, " +
                        std::to_string(labels.size()) + " labels");
      std::vector<ChartRecipe> recipes;
      for (size_t i = 0; i < files.size(); ++i)
        recipes.push_back(
            {labels.empty() ? fs::path(files[i]).parent_path().filename().string() : labels[i], &docs[i]});
      write_png(args.get("chart"),
                recipe_chart(recipes, args.get("row", "generated, effort term 0.00"),
                             {"fid", "fid_k", "fid_g", "top1", "mm_dist", "foot_skate", "jerk", "pfc"}));
      log::info("wrote ", args.get("chart"));
    }
    if (!args.has("json")) {
      // The first recipe against each of the others.
      for (size_t i = 1; i < files.size(); ++i)
        std::printf(
            "%s%s", i > 1 ? "\n" : "",
            comparison_markdown(compare_recipes(docs[0], files[0], docs[i], files[i], select), files[0], files[i])
                .c_str());
      return 0;
    }
    const auto rows = compare_recipes(docs[0], files[0], docs[1], files[1], select);
    Json out = Json::array();
    for (const auto& r : rows)
      out.push_back({{"row", r.row},
                     {"metric", r.metric},
                     {"mean_a", json_number(r.test.mean_a)},
                     {"mean_b", json_number(r.test.mean_b)},
                     {"n_a", r.test.n_a},
                     {"n_b", r.test.n_b},
                     {"t", json_number(r.test.t)},
                     {"df", json_number(r.test.df)},
                     {"p", json_number(r.test.p)},
                     {"floor_sd", json_number(r.floor_sd)},
                     {"better", r.better},
                     {"verdict", r.verdict}});
    std::printf("%s\n", dump_json(out).c_str());
    return 0;
  }
  const std::string dir = args.require("sweep");
  std::printf("%s", (args.has("json") ? sweep_report_json(dir) : sweep_report_markdown(dir)).c_str());
  return 0;
}

// Runs a protocol's command: its flags read against its schema, the torch threads set where it
// takes --threads.
int run_protocol(const ProtocolCommand& c, const std::vector<std::string>& argv) {
  Args args(argv, c.options, "eval " + c.name);
  if (args.declares("threads")) set_torch_threads(args.integer("threads"));
  return c.run(args);
}

}  // namespace

void add_protocol_commands() {
  for (const ProtocolCommand* c : protocols::commands())
    add_command(Command{"eval " + c->name, c->summary, protocol_usage(*c),
                        [c](const std::vector<std::string>& argv) { return run_protocol(*c, argv); }},
                c->file.c_str(), c->line);
}

EFFORT_COMMAND("eval report",
               "a sweep's evaluations side by side, or two recipes compared over training seeds (Markdown, or --json)",
               "effort eval report --sweep DIR [--json]\n"
               "effort eval report --compare A/standard.json,B/standard.json[,C/standard.json ...] [--json]\n"
               "       [--chart OUT.png [--labels A,B,...] [--row NAME]] [--terms A_TERM,B_TERM]\n\n"
               "  --compare: the generated rows over training seeds of two `eval standard --runs` results, metric\n"
               "  by metric: Welch's t-test over the seeds, and 'separated' only where p < 0.05 and the gap is\n"
               "  larger than the spread of independent real samples (A's floor); else 'not separated at this\n"
               "  sample size', with the seeds per side a test would need. With more files, the first is compared\n"
               "  with each of the others. --chart draws every file's row (--row, the caption-only generated row by\n"
               "  default) per metric: the mean over training seeds with its 95% t-interval over the floor's band.\n"
               "  --terms A_TERM,B_TERM: A's row generated at effort term A_TERM against B's at B_TERM (--compare A\n"
               "  alone: both rows of one result, the term's cost on the same requests). Rows of own-effort requests\n"
               "  add their effort error (effort_mae_peak, effort_mae_collective) beside the quality metrics.",
               run_report_cmd);
}  // namespace effort::cli
