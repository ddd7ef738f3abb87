#include "framework/data/clip_source.h"

#include <archive.h>
#include <archive_entry.h>

#include <algorithm>
#include <filesystem>

#include "framework/core/error.h"
#include "framework/core/strings.h"
#include "framework/motion/npy.h"

namespace fs = std::filesystem;

namespace effort {

namespace {

constexpr la_int64_t kMaxClipBytes = 512LL * 1024 * 1024;

std::string base_name(const std::string& p) { return fs::path(p).filename().string(); }

void read_archive(const std::string& path, const std::function<void(ClipFile&&)>& visit,
                  const std::function<void(double)>& on_bytes) {
  archive* a = archive_read_new();
  archive_read_support_filter_all(a);
  archive_read_support_format_all(a);
  if (archive_read_open_filename(a, path.c_str(), 1 << 16) != ARCHIVE_OK) {
    std::string msg = archive_error_string(a) ? archive_error_string(a) : "unknown error";
    archive_read_free(a);
    throw Error(ErrorCode::kInvalidArgument, path, "cannot open archive: " + msg);
  }
  archive_entry* entry;
  int r;
  while ((r = archive_read_next_header(a, &entry)) == ARCHIVE_OK) {
    std::string name = archive_entry_pathname(entry) ? archive_entry_pathname(entry) : "";
    if (archive_entry_filetype(entry) != AE_IFREG || !ends_with(name, ".bvh")) {
      archive_read_data_skip(a);
      continue;
    }
    la_int64_t size = archive_entry_size(entry);
    if (size > kMaxClipBytes) {
      archive_read_free(a);
      throw Error(ErrorCode::kInvalidArgument, path + ":" + name,
                  "entry too large (" + std::to_string(size) + " bytes)");
    }
    ClipFile clip{base_name(name), path, {}};
    clip.text.resize(static_cast<size_t>(std::max<la_int64_t>(size, 0)));
    la_ssize_t got = size > 0 ? archive_read_data(a, clip.text.data(), clip.text.size()) : 0;
    if (got < 0 || got != size) {
      std::string msg = archive_error_string(a) ? archive_error_string(a) : "short read";
      archive_read_free(a);
      throw Error(ErrorCode::kInvalidArgument, path + ":" + name, "corrupt archive: " + msg);
    }
    if (on_bytes) on_bytes(static_cast<double>(archive_filter_bytes(a, -1)));
    visit(std::move(clip));
  }
  if (r != ARCHIVE_EOF) {
    std::string msg = archive_error_string(a) ? archive_error_string(a) : "unknown error";
    archive_read_free(a);
    throw Error(ErrorCode::kInvalidArgument, path, "corrupt or truncated archive: " + msg);
  }
  archive_read_free(a);
}

bool is_archive(const std::string& p) {
  return ends_with(p, ".tar.xz") || ends_with(p, ".tar.gz") || ends_with(p, ".tar") || ends_with(p, ".txz");
}

}  // namespace

std::vector<std::string> for_each_clip(const std::string& source, const std::function<void(ClipFile&&)>& visit,
                                       const std::function<void(double, double)>& progress) {
  std::error_code ec;
  if (!fs::exists(source, ec)) throw Error(ErrorCode::kNotFound, source, "data source does not exist");
  std::vector<std::string> archives, bvhs, licences;
  if (fs::is_regular_file(source) && is_archive(source)) {
    archives.push_back(source);
  } else if (fs::is_directory(source)) {
    for (auto it = fs::recursive_directory_iterator(source, fs::directory_options::skip_permission_denied, ec);
         it != fs::recursive_directory_iterator(); it.increment(ec)) {
      if (ec) break;
      if (!it->is_regular_file()) continue;
      std::string p = it->path().string();
      std::string b = base_name(p);
      if (is_archive(p))
        archives.push_back(p);
      else if (ends_with(b, ".bvh"))
        bvhs.push_back(p);
      else if (starts_with(b, "LICENSE"))
        licences.push_back(p);
    }
  } else {
    throw Error(ErrorCode::kInvalidArgument, source, "expected a folder or a .tar.xz archive");
  }
  // Unpacked copies of clips that are also in an archive (the samples/ folder) are read once.
  if (!archives.empty()) bvhs.clear();
  std::sort(archives.begin(), archives.end());
  std::sort(bvhs.begin(), bvhs.end());
  std::sort(licences.begin(), licences.end());
  if (archives.empty() && bvhs.empty())
    throw Error(ErrorCode::kNotFound, source, "no .bvh files or .tar.xz archives found");

  double total = 0, done_before = 0;
  for (const auto& a : archives) total += static_cast<double>(fs::file_size(a));
  for (const auto& b : bvhs) total += static_cast<double>(fs::file_size(b));
  for (const auto& a : archives) {
    read_archive(a, visit, [&](double bytes) {
      if (progress) progress(done_before + bytes, total);
    });
    done_before += static_cast<double>(fs::file_size(a));
  }
  for (const auto& b : bvhs) {
    visit(ClipFile{base_name(b), b, read_file(b)});
    done_before += static_cast<double>(fs::file_size(b));
    if (progress) progress(done_before, total);
  }
  return licences;
}

}  // namespace effort
