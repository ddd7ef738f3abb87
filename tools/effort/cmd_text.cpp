// effort text tokenize --encoder clip --vocab FILE "TEXT": CLIP token ids as a JSON list.
#include <cstdio>

#include "framework/core/error.h"
#include "framework/core/shared_data.h"
#include "framework/core/strings.h"
#include "framework/sampling/run_sampler.h"
#include "plugins/text/clip/clip_tokenizer.h"
#include "tools/effort/command.h"
#include "tools/effort/request_flags.h"

namespace effort::cli {
namespace {

int run_tokenize(const std::vector<std::string>& argv) {
  Args args(argv, {"encoder", "vocab", "context"}, {"pad"}, "text tokenize");
  std::string enc = args.get("encoder", "clip");
  if (enc != "clip")
    throw Error(ErrorCode::kInvalidArgument, "text tokenize", "--encoder must be clip, got '" + enc + "'");
  ClipTokenizer tok(args.get("vocab", shared_data_dir() + "/data/clip/bpe_simple_vocab_16e6.txt.gz"));
  std::string text = join(args.positional(), " ");
  int context = static_cast<int>(parse_long(args.get("context", "77"), "--context"));
  if (context < 2 || context > 100000)
    throw Error(ErrorCode::kInvalidArgument, "text tokenize", "--context must be in [2, 100000]");
  std::vector<int64_t> ids = tok.tokenize(text, context);
  if (!args.has("pad"))
    while (!ids.empty() && ids.back() == 0) ids.pop_back();
  std::string out = "[";
  for (size_t i = 0; i < ids.size(); ++i) out += (i ? ", " : "") + std::to_string(ids[i]);
  std::printf("%s]\n", out.c_str());
  return 0;
}

// The words a run's text encoder knows, one per line; with a prompt, the prompt's words it does
// not know instead (exit status 1 when there are some, so a script can check its prompts).
int run_vocab(const std::vector<std::string>& argv) {
  Args args(argv, {"run"}, {}, "text vocab");
  RunSampler sampler(args.require("run"));
  if (!args.positional().empty()) {
    const std::vector<std::string> unknown = sampler.unknown_words(join(args.positional(), " "));
    for (const auto& w : unknown) std::printf("%s\n", w.c_str());
    return unknown.empty() ? 0 : 1;
  }
  const std::vector<std::string> words = sampler.vocabulary();
  if (words.empty()) {
    std::printf("this run's text encoder (%s) reads any text: it has no unknown words\n",
                sampler.config().root()["text"]["type"].as<std::string>("learned").c_str());
    return 0;
  }
  for (const auto& w : words) std::printf("%s\n", w.c_str());
  return 0;
}

}  // namespace
EFFORT_COMMAND("text vocab", "the words a trained run's text encoder knows (or a prompt's words it does not)",
               "effort text vocab --run DIR [\"PROMPT\"]\n\n"
               "  Without a prompt: every word the run's learned text encoder knows, one per line, most frequent in\n"
               "  training first. With one: the prompt's words it does not know, one per line, and exit status 1 if\n"
               "  there are any.",
               run_vocab);
EFFORT_COMMAND("text tokenize", "CLIP token ids of a text (start and end tokens included) as JSON",
               "effort text tokenize --encoder clip [--vocab bpe_simple_vocab_16e6.txt.gz] [--pad] \"TEXT\"",
               run_tokenize);
}  // namespace effort::cli
