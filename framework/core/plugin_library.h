#pragma once
// Plugin libraries loaded at run time: a shared library built against the installed SDK
// (find_package(effort)) holds plugins that register themselves as the tree's do, plus one
// EFFORT_PLUGIN_LIBRARY() line that states the SDK and LibTorch versions it was built with. It
// is named by an experiment file's `plugins:` list, by EFFORT_PLUGIN_PATH or by `--plugin LIB`,
// and a run records the libraries it was trained with (framework/run/run_plugins.h).
#include <functional>
#include <string>
#include <vector>

namespace effort {

/// The SDK's version: a library built against another is refused.
inline constexpr const char* kSdkVersion = "0.4";

/// What a plugin library states of itself (EFFORT_PLUGIN_LIBRARY defines it).
struct PluginLibraryAbi {
  const char* sdk_version;
  const char* torch_version;  // "" for a library that does not use LibTorch
};

/// The LibTorch version the framework was built with ("" when it was built without).
const char* framework_torch_version();

/// A loaded plugin library: its path (canonical), the SHA-256 of its bytes and what it registered.
struct PluginLibrary {
  std::string path, digest;
  int registrations = 0;
};

/// Opens the plugin library at `path` (`named_by` says where it was named, for errors) and
/// registers its plugins; a library already loaded is not loaded again. Errors (kConfig, naming
/// the file): no such file, not a loadable library (the loader's message), no
/// EFFORT_PLUGIN_LIBRARY, an SDK or LibTorch version other than this program's (both named), no
/// plugins, or a name registered already (both places).
const PluginLibrary& load_plugin_library(const std::string& path, const std::string& named_by);

/// Every library of EFFORT_PLUGIN_PATH: colon-separated files, or folders whose *.so files load.
void load_plugin_path_from_environment();

/// The libraries loaded so far, in order.
std::vector<PluginLibrary> loaded_plugin_libraries();

/// The SHA-256 of a file's bytes, in hex.
std::string file_sha256(const std::string& path);

// For registration.cpp and the loader: registrations made while a library opens are held, then
// run once its versions have been checked.
void hold_registrations();
std::vector<std::function<void()>> held_registrations();
void run_registrations(const std::string& library, const std::vector<std::function<void()>>& registrations);

}  // namespace effort

#ifndef EFFORT_PLUGIN_TORCH_VERSION
#if __has_include(<torch/version.h>)
#include <torch/version.h>
#define EFFORT_PLUGIN_TORCH_VERSION TORCH_VERSION
#else
#define EFFORT_PLUGIN_TORCH_VERSION ""
#endif
#endif

/// Once per plugin library: the versions it was built against, read before its plugins register.
#define EFFORT_PLUGIN_LIBRARY()                     \
  extern "C" __attribute__((visibility("default"))) \
  const ::effort::PluginLibraryAbi effort_plugin_library_abi = {::effort::kSdkVersion, EFFORT_PLUGIN_TORCH_VERSION}
