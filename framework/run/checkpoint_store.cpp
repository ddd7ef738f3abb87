#include "framework/run/checkpoint_store.h"

#include <fcntl.h>
#include <unistd.h>

#include <torch/torch.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "framework/core/error.h"
#include "framework/core/fault_point.h"
#include "framework/core/file_io.h"
#include "framework/core/log.h"
#include "framework/run/checkpoint_files.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

const char* const kCheckpointFiles[] = {"model.pt", "optimizer.pt"};

void fsync_path(const std::string& p) {
  int fd = ::open(p.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

std::string ckpt_name(long step) {
  char b[32];
  std::snprintf(b, sizeof b, "ckpt-%08ld", step);
  return b;
}

std::vector<std::string> checkpoints_newest_first(const std::string& dir) {
  std::vector<std::string> all;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return all;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::string n = e.path().filename().string();
    if (n.rfind("ckpt-", 0) == 0 && n.find(".tmp") == std::string::npos && n.find(".old") == std::string::npos)
      all.push_back(n);
  }
  std::sort(all.rbegin(), all.rend());
  for (auto& n : all) n = dir + "/" + n;
  return all;
}

}  // namespace

void CheckpointStore::save(const CheckpointState& state, bool best, int keep_last,
                           const std::function<void(const std::string& folder)>& write_archives) const {
  auto write = [&](const std::string& target) {
    std::string tmp = target + ".tmp";
    std::error_code ec;
    fs::remove_all(tmp, ec);
    fs::create_directories(tmp);
    write_archives(tmp);
    YAML::Emitter e;
    e << YAML::BeginMap << YAML::Key << "step" << YAML::Value << state.step << YAML::Key << "val_loss" << YAML::Value
      << state.val_loss << YAML::Key << "best_val_loss" << YAML::Value << state.best_val_loss << YAML::Key << "extra"
      << YAML::Value << state.extra << YAML::Key << "files" << YAML::Value << YAML::BeginMap;
    for (const char* f : kCheckpointFiles) {
      std::string bytes = read_file(tmp + "/" + f);
      e << YAML::Key << f << YAML::Value << YAML::BeginMap << YAML::Key << "bytes" << YAML::Value << bytes.size()
        << YAML::Key << "fnv1a64" << YAML::Value << digest_hex(bytes) << YAML::EndMap;
    }
    e << YAML::EndMap << YAML::EndMap;
    write_file_atomic(tmp + "/state.yaml", std::string(e.c_str()) + "\n");
    for (const char* f : kCheckpointFiles) fsync_path(tmp + "/" + f);
    fsync_directory(tmp);
    fault_point("checkpoint.before_rename");
    // The new folder takes the old one's place in one step (an exchange where there is an old
    // one), so that at every moment `target` is a complete checkpoint, old or new: removing the
    // old one first would leave a window with no best/ at all.
    const std::string old = target + ".old";
    fs::remove_all(old, ec);
    if (fs::exists(target, ec)) {
      if (::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
        fs::rename(tmp, old);  // the old checkpoint, exchanged out
      } else if (errno == EINVAL || errno == ENOSYS || errno == ENOTSUP) {
        // A filesystem without exchange (NFS, some FUSE): the old one steps aside first, and a
        // reader that finds no target takes target.old (load_weights), so one is always whole.
        fs::rename(target, old);
        fsync_directory(dir_);
        fs::rename(tmp, target);
      } else {
        throw Error(ErrorCode::kIo, target,
                    std::string("cannot put the new checkpoint in place: ") + std::strerror(errno));
      }
    } else {
      fs::rename(tmp, target);
    }
    fsync_directory(dir_);
    if (target == dir_ + "/best") fault_point("checkpoint.best_swap");
    fs::remove_all(old, ec);
  };
  if (best) write(dir_ + "/best");
  write(dir_ + "/" + ckpt_name(state.step));
  auto all = checkpoints_newest_first(dir_);
  for (size_t i = static_cast<size_t>(keep_last); i < all.size(); ++i) fs::remove_all(all[i]);
}

CheckpointState CheckpointStore::parse_state(const std::string& text, const std::string& source) {
  try {
    YAML::Node st = YAML::Load(text);
    CheckpointState s;
    s.step = st["step"].as<long>();
    s.val_loss = st["val_loss"] ? st["val_loss"].as<double>() : 0.0;
    s.best_val_loss = st["best_val_loss"].as<double>();
    if (st["extra"]) s.extra = st["extra"].as<std::string>();
    return s;
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::kInvalidArgument, source, std::string("unreadable checkpoint state: ") + e.what());
  }
}

std::string CheckpointStore::latest(const std::string& dir) {
  auto all = checkpoints_newest_first(dir);
  return all.empty() ? "" : all.front();
}

std::string CheckpointStore::check(const std::string& ckpt) {
  YAML::Node st;
  try {
    st = YAML::Load(read_file(ckpt + "/state.yaml"));
  } catch (const std::exception& e) {
    return ckpt + "/state.yaml: " + e.what();
  }
  if (!st.IsMap() || !st["step"]) return ckpt + "/state.yaml: no step recorded";
  // Without its files' sizes and digests a checkpoint cannot be checked, so it is not trusted.
  if (!st["files"] || !st["files"].IsMap())
    return ckpt + "/state.yaml: no files block (the sizes and digests of model.pt and optimizer.pt)";
  for (const char* f : kCheckpointFiles) {
    std::string path = ckpt + "/" + f;
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return path + ": missing";
    const YAML::Node rec = st["files"][f];
    if (!rec || !rec["bytes"] || !rec["fnv1a64"]) return ckpt + "/state.yaml: no size and digest recorded for " + f;
    uintmax_t size = fs::file_size(path, ec);
    if (size != rec["bytes"].as<uintmax_t>())
      return path + ": " + std::to_string(size) + " bytes, " + rec["bytes"].as<std::string>() +
             " were written (truncated or replaced)";
    if (digest_hex(read_file(path)) != rec["fnv1a64"].as<std::string>())
      return path + ": contents differ from what was written (corrupted)";
  }
  return "";
}

std::string CheckpointStore::newest_complete(const std::string& dir) {
  for (const std::string& ck : checkpoints_newest_first(dir)) {
    std::string why = check(ck);
    if (why.empty()) return ck;
    log::warn("checkpoint ", ck, " is unusable (", why, "); falling back to the next older one");
  }
  return "";
}

void CheckpointStore::load_weights(const std::string& dir, torch::nn::Module& module) {
  // best/ is what a run serves: when it exists it must verify (never another checkpoint in its
  // place); a stage that never validated has none, and then the latest is used, and said so.
  std::string src = dir + "/best";
  std::error_code ec;
  // Stopped between the two renames of a filesystem without exchange: the previous best.
  if (!fs::is_directory(src, ec) && fs::is_directory(src + ".old", ec)) src += ".old";
  if (!fs::is_directory(src, ec)) {
    src = latest(dir);
    if (src.empty()) throw Error(ErrorCode::kNotFound, dir, "no checkpoint to load (train this stage first)");
    log::warn(dir, " has no best/ checkpoint (the stage never validated); loading the latest, ", src);
  }
  std::string why = check(src);
  if (!why.empty()) throw Error(ErrorCode::kInvalidArgument, why, "cannot load weights");
  load_module_checked(module, read_file(src + "/model.pt"), src + "/model.pt");
}

}  // namespace effort
