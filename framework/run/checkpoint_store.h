#pragma once
// A stage's checkpoint folder, kept apart from the loop that writes it (as torchtitan keeps its
// CheckpointManager beside its trainer): DIR/ckpt-NNNNNNNN (the newest few) and DIR/best, each
// holding model.pt, optimizer.pt and state.yaml (step, losses, extra state, and every file's size
// and digest). Writes are atomic (a .tmp folder renamed into place); reads check each file against
// its digest and fall back past a damaged checkpoint. Training writes; sampling and evaluation read.
#include <functional>
#include <string>

namespace torch::nn {
class Module;
}

namespace effort {

/// One checkpoint's state.yaml, less the files' digests.
struct CheckpointState {
  long step = 0;
  double val_loss = 0, best_val_loss = 0;
  std::string extra;  // a stage's own state (the denoiser's: nothing; a caller's opaque text)
};

class CheckpointStore {
 public:
  explicit CheckpointStore(std::string dir) : dir_(std::move(dir)) {}
  const std::string& dir() const { return dir_; }

  /// Writes DIR/ckpt-<step>, and DIR/best too when `best`: `write_archives(folder)` puts model.pt
  /// and optimizer.pt in the folder, the store adds state.yaml with their digests. Then only the
  /// newest `keep_last` ckpt-* folders are kept.
  void save(const CheckpointState& state, bool best, int keep_last,
            const std::function<void(const std::string& folder)>& write_archives) const;

  /// Parses the text of a state.yaml (one that check() accepted).
  static CheckpointState parse_state(const std::string& state_yaml, const std::string& source);
  /// The latest ckpt-* folder in `dir`, or "".
  static std::string latest(const std::string& dir);
  /// The newest checkpoint of `dir` whose files match their recorded digests, or ""; each newer
  /// one that does not is reported with the file at fault.
  static std::string newest_complete(const std::string& dir);
  /// Why `ckpt` cannot be trusted ("" if it can): a missing, truncated or altered file, named.
  static std::string check(const std::string& ckpt);
  /// Loads the weights of `dir`/best (or the latest checkpoint), checked, into `module`.
  static void load_weights(const std::string& dir, torch::nn::Module& module);

 private:
  std::string dir_;
};

}  // namespace effort
