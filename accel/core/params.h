// Typed, schema-checked parameters for the `name:key=value,...` specs of accelerators, scenes
// and workloads. An unknown key, a malformed value or a value out of range is an InputError
// that lists what the schema offers, so a misspelt option never silently becomes a default.
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace rb {

enum class ParamType { Int, Float, Bool, Choice, Text };

struct ParamSpec {
    std::string key;
    ParamType type = ParamType::Int;
    std::string default_value;
    std::string help;
    std::vector<std::string> choices;  ///< for Choice
    double min = -1e300, max = 1e300;  ///< inclusive range for Int and Float
};

using ParamSchema = std::vector<ParamSpec>;

/// The validated values of one spec, with defaults filled in.
class Params {
public:
    Params() = default;
    Params(const ParamSchema& schema, std::string_view text, std::string_view owner);

    long long get_int(const std::string& key) const;
    double get_float(const std::string& key) const;
    bool get_bool(const std::string& key) const;
    const std::string& get(const std::string& key) const;  ///< Choice and Text
    bool has(const std::string& key) const { return values_.count(key) != 0; }

    /// Every key in schema order, defaults included: the `params` column of results.csv.
    std::string canonical() const;

private:
    const ParamSpec& spec(const std::string& key) const;
    ParamSchema schema_;
    std::map<std::string, std::string> values_;
};

/// A spec split at its first ':' into a name and its parameter text.
struct Spec {
    std::string name;
    std::string args;
    std::string text() const { return args.empty() ? name : name + ":" + args; }
};
Spec parse_spec(std::string_view text);

/// "N=…" help lines for `raybench list`.
std::string describe(const ParamSchema& schema, std::string_view indent);

/// Parses a byte count such as 512M, 8G or 1048576.
size_t parse_bytes(std::string_view text, std::string_view what);

}  // namespace rb
