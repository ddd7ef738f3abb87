#include "framework/core/config.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/plugin_library.h"
#include "framework/core/strings.h"

namespace fs = std::filesystem;

namespace effort {

std::string Source::str() const {
  if (line <= 0) return file;
  return file + ":" + std::to_string(line) + ":" + std::to_string(col);
}

std::vector<std::string> split_path(const std::string& dotted) {
  if (dotted.empty()) return {};
  return split(dotted, '.');
}

std::string join_path(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

namespace {

std::string mark_str(const std::string& file, const YAML::Mark& m) {
  return file + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
}

// An experiment file is a few hundred nodes; aliases of aliases can make a tiny file name a tree
// of billions, which every walk of the config would expand.
constexpr size_t kMaxYamlNodes = 100000, kMaxYamlDepth = 64;

void check_yaml_size(const YAML::Node& n, const std::string& name, size_t depth, size_t& nodes) {
  if (++nodes > kMaxYamlNodes)
    throw Error(ErrorCode::kConfig, name,
                "the YAML expands to more than " + std::to_string(kMaxYamlNodes) +
                    " nodes (aliases of aliases?); an experiment file is far smaller");
  if (depth > kMaxYamlDepth)
    throw Error(ErrorCode::kConfig, mark_str(name, n.Mark()),
                "the YAML nests deeper than " + std::to_string(kMaxYamlDepth) + " levels");
  if (n.IsMap()) {
    for (auto it = n.begin(); it != n.end(); ++it) {
      check_yaml_size(it->first, name, depth + 1, nodes);
      check_yaml_size(it->second, name, depth + 1, nodes);
    }
  } else if (n.IsSequence()) {
    for (auto it = n.begin(); it != n.end(); ++it) check_yaml_size(*it, name, depth + 1, nodes);
  }
}

YAML::Node parse_yaml(const std::string& text, const std::string& name) {
  try {
    YAML::Node n = YAML::Load(text);
    size_t nodes = 0;
    check_yaml_size(n, name, 0, nodes);
    return n;
  } catch (const YAML::ParserException& e) {
    throw Error(ErrorCode::kConfig, mark_str(name, e.mark), "malformed YAML: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::kConfig, name, std::string("malformed YAML: ") + e.what());
  }
}

std::string read_text(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw Error(ErrorCode::kNotFound, path, "is a folder, expected a YAML file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kNotFound, path, "cannot open config file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// yaml-cpp's Node has reference semantics and operator= assigns through; these helpers keep
// navigation explicit.
YAML::Node child(const YAML::Node& parent, const std::string& key) {
  if (parent.IsSequence()) {
    char* end = nullptr;
    long idx = std::strtol(key.c_str(), &end, 10);
    if (*end == 0 && idx >= 0 && static_cast<size_t>(idx) < parent.size()) return parent[static_cast<size_t>(idx)];
    return YAML::Node(YAML::NodeType::Undefined);
  }
  if (!parent.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  for (auto it = parent.begin(); it != parent.end(); ++it)
    if (it->first.as<std::string>() == key) return it->second;
  return YAML::Node(YAML::NodeType::Undefined);
}

Config load_recursive(const std::string& path, std::vector<std::string>& stack) {
  std::string canon = fs::weakly_canonical(path).string();
  for (const auto& s : stack)
    if (s == canon)
      throw Error(ErrorCode::kConfig, path, "circular base: include (" + join(stack, " -> ") + " -> " + canon + ")");
  stack.push_back(canon);
  YAML::Node tree = parse_yaml(read_text(path), path);
  if (!tree.IsDefined() || tree.IsNull()) tree = YAML::Node(YAML::NodeType::Map);
  if (!tree.IsMap())
    throw Error(ErrorCode::kConfig, mark_str(path, tree.Mark()),
                "an experiment file must be a YAML mapping at the top level");
  Config merged;
  if (YAML::Node base = tree["base"]) {
    std::string where = mark_str(path, base.Mark());
    std::vector<std::string> bases;
    if (base.IsScalar()) {
      bases.push_back(base.as<std::string>());
    } else if (base.IsSequence()) {
      for (const auto& b : base) {
        if (!b.IsScalar()) throw Error(ErrorCode::kConfig, where, "base: entries must be file paths");
        bases.push_back(b.as<std::string>());
      }
    } else {
      throw Error(ErrorCode::kConfig, where, "base: must be a file path or a list of file paths");
    }
    for (const auto& b : bases) {
      fs::path p = fs::path(b).is_absolute() ? fs::path(b) : fs::path(path).parent_path() / b;
      if (!fs::exists(p)) throw Error(ErrorCode::kConfig, where, "base file '" + p.string() + "' does not exist");
      merged.merge(load_recursive(p.string(), stack));
    }
    tree.remove("base");
  }
  // Plugin libraries load before anything of the file is resolved (their plugins may be named
  // in it); the merged tree keeps their absolute paths, so a run's config.yaml names them.
  if (YAML::Node libs = tree["plugins"]) {
    const std::string where = mark_str(path, libs.Mark());
    if (!(libs.IsSequence() || libs.IsScalar()))
      throw Error(ErrorCode::kConfig, where, "plugins: must be a list of plugin library paths");
    std::vector<std::string> absolute;
    if (const YAML::Node old = merged.at("plugins"); old.IsSequence())
      for (const auto& o : old) absolute.push_back(o.as<std::string>());
    std::vector<YAML::Node> entries;
    if (libs.IsScalar()) entries.push_back(libs);
    for (const auto& l : libs) entries.push_back(l);
    for (const YAML::Node& l : entries) {
      if (!l.IsScalar()) throw Error(ErrorCode::kConfig, where, "plugins: entries must be file paths");
      fs::path p = fs::path(l.as<std::string>());
      if (p.is_relative()) p = fs::path(path).parent_path() / p;
      const std::string loaded = load_plugin_library(p.string(), mark_str(path, l.Mark())).path;
      if (std::find(absolute.begin(), absolute.end(), loaded) == absolute.end()) absolute.push_back(loaded);
    }
    tree["plugins"] = absolute;
  }
  merged.merge(tree, path);
  stack.pop_back();
  return merged;
}

}  // namespace

Config::Config() : root_(YAML::NodeType::Map) {}

Config::Config(const Config& o) : root_(YAML::Clone(o.root_)), sources_(o.sources_), file_(o.file_) {}

Config& Config::operator=(const Config& o) {
  if (this != &o) {
    root_ = YAML::Node();  // detach from the old tree before taking the clone
    root_.reset(YAML::Clone(o.root_));
    sources_ = o.sources_;
    file_ = o.file_;
  }
  return *this;
}

Config Config::load(const std::string& path) {
  std::vector<std::string> stack;
  Config c = load_recursive(path, stack);
  c.file_ = path;
  return c;
}

Config Config::parse(const std::string& text, const std::string& name) {
  YAML::Node tree = parse_yaml(text, name);
  if (!tree.IsDefined() || tree.IsNull()) tree = YAML::Node(YAML::NodeType::Map);
  if (!tree.IsMap())
    throw Error(ErrorCode::kConfig, mark_str(name, tree.Mark()), "expected a YAML mapping at the top level");
  Config c;
  c.merge(tree, name);
  c.file_ = name;
  return c;
}

void Config::record_sources(const std::string& path, const YAML::Node& node, const SourceOf& source_of) {
  Source s = source_of(path, node);
  if (!s.file.empty()) sources_[path] = s;
  if (node.IsMap()) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      std::string child = join_path(path, it->first.as<std::string>());
      Source ks = source_of(child + "@key", it->first);
      if (!ks.file.empty()) sources_[child + "@key"] = ks;
      record_sources(child, it->second, source_of);
    }
  } else if (node.IsSequence()) {
    for (size_t i = 0; i < node.size(); ++i) record_sources(join_path(path, std::to_string(i)), node[i], source_of);
  }
}

void Config::forget_sources(const std::string& path) {
  for (auto it = sources_.begin(); it != sources_.end();) {
    if (path.empty() || it->first == path || it->first == path + "@key" || starts_with(it->first, path + "."))
      it = sources_.erase(it);
    else
      ++it;
  }
}

void Config::merge_at(const std::string& path, const YAML::Node& node, const SourceOf& source_of) {
  YAML::Node existing = path.empty() ? root_ : at(path);
  // A plugin section that names another `type:` replaces the one it overrides: the old plugin's
  // fields mean nothing to the new one (as a Hydra config group swaps its whole option).
  // Read through a const node: a non-const operator[] would add the key to the tree.
  const YAML::Node& old = existing;
  const bool other_plugin = node.IsMap() && node["type"] && old.IsDefined() && old.IsMap() && old["type"] &&
                            node["type"].IsScalar() && old["type"].IsScalar() &&
                            node["type"].Scalar() != old["type"].Scalar();
  if (node.IsMap() && existing.IsDefined() && existing.IsMap() && !other_plugin) {
    Source s = source_of(path, node);
    if (!path.empty() && !s.file.empty() && !sources_.count(path)) sources_[path] = s;
    for (auto it = node.begin(); it != node.end(); ++it) {
      std::string child = join_path(path, it->first.as<std::string>());
      merge_at(child, it->second, source_of);
      Source ks = source_of(child + "@key", it->first);
      if (!ks.file.empty()) sources_[child + "@key"] = ks;
    }
    return;
  }
  forget_sources(path);
  YAML::Node copy = YAML::Clone(node);
  if (path.empty())
    root_ = copy;
  else
    set(path, copy, Source{});
  record_sources(path, node, source_of);
}

void Config::merge(const YAML::Node& tree, const std::string& file, const std::string& prefix) {
  merge_at(prefix, tree, [&file](const std::string&, const YAML::Node& n) {
    if (file.empty()) return Source{};
    YAML::Mark m = n.Mark();
    return Source{file, m.line + 1, m.column + 1};
  });
}

void Config::merge(const Config& other) {
  merge_at("", other.root_, [&other](const std::string& path, const YAML::Node&) {
    auto it = other.sources_.find(path);
    return it == other.sources_.end() ? Source{} : it->second;
  });
}

YAML::Node Config::at(const std::string& dotted) const {
  YAML::Node cur = root_;
  for (const auto& key : split_path(dotted)) {
    YAML::Node next = child(cur, key);
    if (!next.IsDefined()) return next;
    cur.reset(next);
  }
  return cur;
}

bool Config::has(const std::string& dotted) const { return at(dotted).IsDefined(); }

void Config::set(const std::string& dotted, const YAML::Node& value, const Source& source) {
  auto keys = split_path(dotted);
  if (keys.empty()) throw Error(ErrorCode::kConfig, source.str(), "empty config path");
  YAML::Node cur = root_;
  std::string path;
  for (size_t i = 0; i + 1 < keys.size(); ++i) {
    path = join_path(path, keys[i]);
    YAML::Node next = child(cur, keys[i]);
    if (!next.IsDefined() || next.IsNull()) {
      if (cur.IsSequence()) throw Error(ErrorCode::kConfig, source.str(), "'" + path + "': index out of range");
      cur[keys[i]] = YAML::Node(YAML::NodeType::Map);
      next.reset(child(cur, keys[i]));
    } else if (!next.IsMap() && !next.IsSequence()) {
      throw Error(ErrorCode::kConfig, source.str(),
                  "cannot set '" + dotted + "': '" + path + "' is a value, not a mapping");
    }
    cur.reset(next);
  }
  const std::string& last = keys.back();
  if (cur.IsSequence()) {
    char* end = nullptr;
    long idx = std::strtol(last.c_str(), &end, 10);
    if (*end != 0 || idx < 0 || static_cast<size_t>(idx) >= cur.size())
      throw Error(ErrorCode::kConfig, source.str(), "'" + dotted + "': index out of range");
    cur[static_cast<size_t>(idx)] = value;
  } else {
    cur[last] = value;
  }
  if (!source.file.empty()) {
    forget_sources(dotted);
    record_sources(dotted, value, [&source](const std::string&, const YAML::Node&) { return source; });
  }
}

void Config::erase(const std::string& dotted) {
  auto keys = split_path(dotted);
  if (keys.empty()) return;
  std::string parent_path = join(std::vector<std::string>(keys.begin(), keys.end() - 1), ".");
  YAML::Node parent = parent_path.empty() ? root_ : at(parent_path);
  if (parent.IsMap()) parent.remove(keys.back());
  forget_sources(dotted);
}

void Config::apply_override(const std::string& assignment, const Source& source) {
  auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw Error(ErrorCode::kConfig, source.str(), "override '" + assignment + "' must look like key.path=value");
  std::string key = trim(assignment.substr(0, eq));
  std::string text = assignment.substr(eq + 1);
  YAML::Node value;
  try {
    value = YAML::Load(text);
    size_t nodes = 0;
    check_yaml_size(value, source.str(), 0, nodes);  // the same bound as a file's
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::kConfig, source.str(), "override '" + assignment + "': value is not valid YAML: " + e.msg);
  }
  if (!value.IsDefined()) value = YAML::Node(YAML::NodeType::Null);
  // `section.type=other` swaps the plugin, as a base file's section of another type does (merge_at):
  // the old plugin's fields are dropped with it.
  const auto dot = key.rfind('.');
  if (dot != std::string::npos && key.substr(dot + 1) == "type" && has(key) && value.IsScalar()) {
    const YAML::Node current = at(key);
    if (current.IsScalar() && current.Scalar() != value.Scalar()) {
      YAML::Node plugin(YAML::NodeType::Map);
      plugin["type"] = value;
      set(key.substr(0, dot), plugin, source);
      return;
    }
  }
  set(key, value, source);
}

Source Config::source(const std::string& dotted) const {
  std::string path = dotted;
  while (true) {
    auto it = sources_.find(path);
    if (it != sources_.end()) return it->second;
    if (path.empty()) return Source{file_.empty() ? "<config>" : file_};
    auto dot = path.rfind('.');
    path = dot == std::string::npos ? "" : path.substr(0, dot);
  }
}

std::string Config::where(const std::string& dotted) const { return source(dotted).str(); }

Source Config::key_source(const std::string& dotted) const {
  auto it = sources_.find(dotted + "@key");
  return it != sources_.end() ? it->second : source(dotted);
}

namespace {

std::string scalar_text(const YAML::Node& n) {
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

void dump_node(std::ostringstream& os, const YAML::Node& node, const std::string& path, int indent, const Config& cfg,
               bool with_sources);

void dump_value_inline(std::ostringstream& os, const YAML::Node& node, const std::string& path, const Config& cfg,
                       bool with_sources) {
  os << scalar_text(node);
  if (with_sources) os << "  # " << cfg.source(path).str();
  os << "\n";
}

bool is_flat(const YAML::Node& n) {
  if (!n.IsSequence()) return n.IsScalar() || n.IsNull();
  for (const auto& e : n)
    if (!(e.IsScalar() || e.IsNull() || (e.IsSequence() && is_flat(e)))) return false;
  return true;
}

void dump_node(std::ostringstream& os, const YAML::Node& node, const std::string& path, int indent, const Config& cfg,
               bool with_sources) {
  std::string pad(indent, ' ');
  if (node.IsMap()) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      std::string key = it->first.as<std::string>();
      std::string p = join_path(path, key);
      const YAML::Node v = it->second;  // a copy: `it->` yields a temporary proxy
      os << pad << key << ":";
      if ((v.IsMap() && v.size() > 0) || (v.IsSequence() && !is_flat(v))) {
        os << "\n";
        dump_node(os, v, p, indent + 2, cfg, with_sources);
      } else {
        os << " ";
        dump_value_inline(os, v, p, cfg, with_sources);
      }
    }
  } else if (node.IsSequence()) {
    for (size_t i = 0; i < node.size(); ++i) {
      std::string p = join_path(path, std::to_string(i));
      const YAML::Node& v = node[i];
      if (v.IsMap() && v.size() > 0) {
        std::ostringstream inner;
        dump_node(inner, v, p, indent + 2, cfg, with_sources);
        std::string s = inner.str();
        os << pad << "- " << s.substr(indent + 2);
      } else {
        os << pad << "- ";
        dump_value_inline(os, v, p, cfg, with_sources);
      }
    }
  }
}

}  // namespace

std::string Config::dump(bool with_sources) const {
  std::ostringstream os;
  dump_node(os, root_, "", 0, *this, with_sources);
  return os.str();
}

}  // namespace effort
