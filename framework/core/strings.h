#pragma once
// Small string helpers shared by the config reader, registries and CLI.
#include <string>
#include <vector>

namespace effort {

std::vector<std::string> split(const std::string& s, char sep);
std::string join(const std::vector<std::string>& parts, const std::string& sep);
std::string trim(const std::string& s);
bool starts_with(const std::string& s, const std::string& prefix);
bool ends_with(const std::string& s, const std::string& suffix);
size_t edit_distance(const std::string& a, const std::string& b);
/// The candidate closest to `name` by edit distance, or "" if none is reasonably close.
std::string nearest(const std::string& name, const std::vector<std::string>& candidates);
/// ", did you mean 'x'?" or "".
std::string did_you_mean(const std::string& name, const std::vector<std::string>& candidates);
/// Parses a whole string as a finite double; throws effort::Error naming `what` otherwise.
double parse_double(const std::string& s, const std::string& what);
long parse_long(const std::string& s, const std::string& what);
/// `v` with `digits` decimals ("0.2246").
std::string fixed(double v, int digits);
/// `v` with at most `digits` significant digits, as %g writes it ("0.1", "1e-05").
std::string significant(double v, int digits);

}  // namespace effort
