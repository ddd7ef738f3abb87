#pragma once
// Captions for label-only mocap (content + style), written in HumanML3D's text format:
//   "a person walks forward tiredly.#a/DET person/NOUN walk/VERB forward/ADV tiredly/ADV#0.0#0.0"
#include <string>
#include <vector>

namespace effort {

/// One caption line of a HumanML3D text file.
struct Caption {
  std::string text;
  std::vector<std::string> tokens;  // "word/POS"
  double start = 0, end = 0;        // seconds; 0,0 means the whole clip
  std::string line() const;
};

/// Several phrasings of a clip's content and style labels ("wave-left-hand", "active").
/// Unknown labels are phrased from the label text itself.
std::vector<Caption> captions_for_labels(const std::string& content, const std::string& style);

/// Groups motions that share a caption (transitively): motion i's group is the smallest index of
/// a motion it is connected to. Two motions of one group are not negatives of each other for a
/// text-motion evaluator, and one R-precision batch holds at most one motion of a group.
std::vector<size_t> shared_caption_groups(const std::vector<std::vector<std::string>>& captions);

/// Parses one line "text#tokens#start#end"; throws naming `where` when malformed.
Caption parse_caption_line(const std::string& line, const std::string& where);

}  // namespace effort
