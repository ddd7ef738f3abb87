// effort_api_reference DESCRIPTOR_SET: the gRPC and HTTP reference (docs/reference/api.md) as
// Markdown, from the service contract's own comments. The descriptor set is protoc's, built with
// --include_source_info (build/proto/effort/v1/motion.desc), so the reference cannot drift from
// proto/effort/v1/motion.proto: a test compares the checked-in page with this program's output.
#include <google/protobuf/descriptor.pb.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

using google::protobuf::DescriptorProto;
using google::protobuf::FieldDescriptorProto;
using google::protobuf::FileDescriptorProto;

// The comments protoc kept, by the path of the element they belong to.
class Comments {
 public:
  explicit Comments(const FileDescriptorProto& f) {
    for (const auto& loc : f.source_code_info().location()) {
      std::vector<int> path(loc.path().begin(), loc.path().end());
      std::string text = loc.leading_comments();
      if (!loc.trailing_comments().empty()) text += (text.empty() ? "" : " ") + loc.trailing_comments();
      if (!text.empty()) by_path_[path] = text;
      if (path == std::vector<int>{12} && loc.leading_detached_comments_size() > 0)
        file_ = loc.leading_detached_comments(0);
    }
  }
  // One paragraph: the comment's lines joined, Markdown-safe in a table cell.
  std::string at(const std::vector<int>& path, bool cell = false) const {
    auto it = by_path_.find(path);
    if (it == by_path_.end()) return "";
    return flatten(it->second, cell);
  }
  // The file's own comment: the one above `syntax` (attached, or detached by a blank line).
  std::string file() const { return flatten(file_.empty() ? at({12}) : file_, false); }

 private:
  static std::string flatten(const std::string& text, bool cell) {
    std::string out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
      size_t b = line.find_first_not_of(' ');
      if (b == std::string::npos) continue;
      line = line.substr(b);
      while (!line.empty() && line.back() == ' ') line.pop_back();
      out += (out.empty() ? "" : " ") + line;
    }
    if (cell) {
      std::string escaped;
      for (char c : out) escaped += c == '|' ? std::string("\\|") : std::string(1, c);
      return escaped;
    }
    return out;
  }
  std::map<std::vector<int>, std::string> by_path_;
  std::string file_;
};

std::string short_name(const std::string& full, const std::string& package) {
  const std::string prefix = "." + package + ".";
  return full.rfind(prefix, 0) == 0 ? full.substr(prefix.size()) : full;
}

std::string scalar(FieldDescriptorProto::Type t) {
  switch (t) {
    case FieldDescriptorProto::TYPE_DOUBLE:
      return "double";
    case FieldDescriptorProto::TYPE_FLOAT:
      return "float";
    case FieldDescriptorProto::TYPE_INT64:
      return "int64";
    case FieldDescriptorProto::TYPE_UINT64:
      return "uint64";
    case FieldDescriptorProto::TYPE_INT32:
      return "int32";
    case FieldDescriptorProto::TYPE_UINT32:
      return "uint32";
    case FieldDescriptorProto::TYPE_BOOL:
      return "bool";
    case FieldDescriptorProto::TYPE_STRING:
      return "string";
    case FieldDescriptorProto::TYPE_BYTES:
      return "bytes";
    default:
      return "?";
  }
}

std::string type_of(const FieldDescriptorProto& f, const DescriptorProto& owner, const std::string& package) {
  std::string base = f.type_name().empty() ? scalar(f.type()) : short_name(f.type_name(), package);
  // A map field is a repeated nested *Entry message with map_entry set.
  for (const auto& nested : owner.nested_type())
    if (nested.options().map_entry() && base == owner.name() + "." + nested.name()) {
      const auto& k = nested.field(0);
      const auto& v = nested.field(1);
      return "map<" + scalar(k.type()) + ", " +
             (v.type_name().empty() ? scalar(v.type()) : short_name(v.type_name(), package)) + ">";
    }
  if (f.label() == FieldDescriptorProto::LABEL_REPEATED) return "repeated " + base;
  if (f.proto3_optional()) return "optional " + base;
  return base;
}

std::string anchor(const std::string& name) {
  std::string a;
  for (char c : name) a += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return a;
}

// A type named in a table links to its section when the page has one.
std::string linked(const std::string& type, const std::map<std::string, bool>& sections) {
  for (const auto& [name, yes] : sections) {
    const size_t at = type.find(name);
    if (yes && at != std::string::npos && (at == 0 || type[at - 1] == ' ' || type[at - 1] == '<') &&
        (at + name.size() == type.size() || type[at + name.size()] == '>'))
      return type.substr(0, at) + "[" + name + "](#" + anchor(name) + ")" + type.substr(at + name.size());
  }
  return type;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: effort_api_reference DESCRIPTOR_SET (protoc --include_source_info)\n");
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  google::protobuf::FileDescriptorSet set;
  if (!in || !set.ParseFromIstream(&in) || set.file_size() == 0) {
    std::fprintf(stderr, "%s: not a readable descriptor set\n", argv[1]);
    return 1;
  }
  std::ostringstream o;
  o << "# Service reference (gRPC and HTTP)\n\n"
    << "Generated from the comments of `proto/effort/v1/*.proto` by `effort_api_reference`; edit the\n"
    << "proto, then run `build/tools/effort_api_reference build/proto/effort/v1/motion.desc >\n"
    << "docs/reference/api.md` (a test fails while this page differs). How to run the server, the\n"
    << "clients and the HTTP front's rules: [serving](../serving.md).\n";
  for (const auto& f : set.file()) {
    const Comments c(f);
    const std::string pkg = f.package();
    std::map<std::string, bool> sections;
    for (const auto& m : f.message_type()) sections[m.name()] = true;
    for (const auto& e : f.enum_type()) sections[e.name()] = true;
    o << "\n`" << f.name() << "`, package `" << pkg << "`. " << c.file() << "\n";
    for (int s = 0; s < f.service_size(); ++s) {
      const auto& svc = f.service(s);
      o << "\n## " << svc.name() << "\n\n"
        << c.at({6, s}) << "\n\n| RPC | request | response | what it does |\n"
        << "| --- | --- | --- | --- |\n";
      for (int r = 0; r < svc.method_size(); ++r) {
        const auto& m = svc.method(r);
        o << "| `" << m.name() << "` | " << linked(short_name(m.input_type(), pkg), sections) << " | "
          << (m.server_streaming() ? "stream " : "") << linked(short_name(m.output_type(), pkg), sections) << " | "
          << c.at({6, s, 2, r}, true) << " |\n";
      }
    }
    o << "\n## Messages\n";
    for (int i = 0; i < f.message_type_size(); ++i) {
      const auto& m = f.message_type(i);
      o << "\n### " << m.name() << "\n\n";
      const std::string doc = c.at({4, i});
      if (!doc.empty()) o << doc << "\n\n";
      if (m.field_size() == 0) {
        o << "No fields.\n";
        continue;
      }
      o << "| field | number | type | meaning |\n| --- | --- | --- | --- |\n";
      for (int k = 0; k < m.field_size(); ++k) {
        const auto& fd = m.field(k);
        std::string type = linked(type_of(fd, m, pkg), sections);
        if (fd.has_oneof_index() && !fd.proto3_optional())
          type += " (one of `" + m.oneof_decl(fd.oneof_index()).name() + "`)";
        o << "| `" << fd.name() << "` | " << fd.number() << " | " << type << " | " << c.at({4, i, 2, k}, true)
          << " |\n";
      }
    }
    if (f.enum_type_size() > 0) o << "\n## Enums\n";
    for (int i = 0; i < f.enum_type_size(); ++i) {
      const auto& e = f.enum_type(i);
      o << "\n### " << e.name() << "\n\n";
      const std::string doc = c.at({5, i});
      if (!doc.empty()) o << doc << "\n\n";
      o << "| value | number | meaning |\n| --- | --- | --- |\n";
      for (int k = 0; k < e.value_size(); ++k)
        o << "| `" << e.value(k).name() << "` | " << e.value(k).number() << " | " << c.at({5, i, 2, k}, true) << " |\n";
    }
  }
  std::cout << o.str();
  return 0;
}
