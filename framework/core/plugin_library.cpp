#include "framework/core/plugin_library.h"

#include <dlfcn.h>
#include <openssl/evp.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/schema.h"
#include "framework/core/strings.h"

namespace effort {
namespace {

namespace fs = std::filesystem;

std::mutex g_mutex;
std::vector<PluginLibrary>& libraries() {
  static auto* l = new std::vector<PluginLibrary>;  // never destroyed: their plugins stay registered
  return *l;
}

std::string canonical_path(const std::string& path, const std::string& named_by) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw Error(ErrorCode::kConfig, named_by, "plugin library '" + path + "' does not exist (or is not a file)");
  return fs::canonical(path, ec).string();
}

}  // namespace

const char* framework_torch_version() {
#ifdef EFFORT_TORCH_VERSION
  return EFFORT_TORCH_VERSION;
#else
  return "";
#endif
}

std::string file_sha256(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kIo, path, "cannot be read");
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) EVP_DigestUpdate(ctx, buf, static_cast<size_t>(in.gcount()));
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_DigestFinal_ex(ctx, md, &n);
  EVP_MD_CTX_free(ctx);
  std::string hex;
  char two[3];
  for (unsigned int i = 0; i < n; ++i) std::snprintf(two, sizeof two, "%02x", md[i]), hex += two;
  return hex;
}

const PluginLibrary& load_plugin_library(const std::string& path, const std::string& named_by) {
  std::lock_guard<std::mutex> lock(g_mutex);
  const std::string canon = canonical_path(path, named_by);
  for (const PluginLibrary& l : libraries())
    if (l.path == canon) return l;
  const std::string where = named_by.empty() ? canon : named_by;
  hold_registrations();
  // RTLD_GLOBAL: a plugin's types (its schema, its classes' typeinfo) resolve to the framework's
  // one copy, so a plugin library and the program share one set of registries.
  void* handle = dlopen(canon.c_str(), RTLD_NOW | RTLD_GLOBAL);
  std::vector<std::function<void()>> held = held_registrations();
  if (!handle) {
    const char* why = dlerror();
    throw Error(ErrorCode::kConfig, where,
                "cannot load plugin library " + canon + ": " + (why ? why : "not a shared library"));
  }
  const auto* abi = static_cast<const PluginLibraryAbi*>(dlsym(handle, "effort_plugin_library_abi"));
  if (!abi)
    throw Error(
        ErrorCode::kConfig, where,
        canon +
            " is not an effort plugin library: it has no EFFORT_PLUGIN_LIBRARY() (framework/core/plugin_library.h)");
  if (std::string(abi->sdk_version) != kSdkVersion)
    throw Error(ErrorCode::kConfig, where,
                canon + " was built against effort SDK " + abi->sdk_version + "; this program is SDK " + kSdkVersion +
                    ": rebuild the plugin against the installed SDK");
  const std::string torch = abi->torch_version ? abi->torch_version : "";
  if (!torch.empty() && torch != framework_torch_version())
    throw Error(ErrorCode::kConfig, where,
                canon + " was built against LibTorch " + torch + "; this program runs LibTorch " +
                    framework_torch_version() + ": rebuild the plugin with the same LibTorch");
  if (held.empty())
    throw Error(ErrorCode::kConfig, where,
                canon + " registers no plugins (no EFFORT_REGISTER or other registration in it)");
  run_registrations(canon, held);
  libraries().push_back({canon, file_sha256(canon), static_cast<int>(held.size())});
  log::debug("plugins: loaded ", canon, " (", held.size(), " registrations)");
  return libraries().back();
}

void load_plugin_path_from_environment() {
  const char* env = std::getenv("EFFORT_PLUGIN_PATH");
  if (!env || !*env) return;
  for (const std::string& entry : split(env, ':')) {
    if (entry.empty()) continue;
    std::error_code ec;
    if (fs::is_directory(entry, ec)) {
      std::vector<std::string> found;
      for (const auto& f : fs::directory_iterator(entry, ec))
        if (f.path().extension() == ".so") found.push_back(f.path().string());
      std::sort(found.begin(), found.end());
      for (const auto& f : found) load_plugin_library(f, "EFFORT_PLUGIN_PATH (" + entry + ")");
    } else {
      load_plugin_library(entry, "EFFORT_PLUGIN_PATH");
    }
  }
}

std::vector<PluginLibrary> loaded_plugin_libraries() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return libraries();
}

}  // namespace effort

namespace effort {
namespace {

Field plugins_field() {
  Schema s;
  s.string_list("plugins", {},
                "plugin libraries (.so, built against the installed SDK) to load before the rest of the file is "
                "read; paths relative to the file that names them");
  return s.fields().front();
}

}  // namespace
}  // namespace effort

EFFORT_EXPERIMENT_SECTION(::effort::plugins_field());
