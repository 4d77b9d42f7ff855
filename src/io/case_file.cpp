// Case files: INI text read with Boost's config-file parser, overrides, each value checked
// against its key (case_keys.hpp), the checks between keys, and the resolved case written back
// as INI text.
#include "wearstep/io/case.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string_view>
#include <system_error>
#include <utility>
#include <variant>
#include <vector>

#include <boost/program_options/errors.hpp>
#include <boost/program_options/options_description.hpp>
#include <boost/program_options/parsers.hpp>
#include <boost/program_options/value_semantic.hpp>

#include "case_keys.hpp"
#include "wearstep/core/error.hpp"

namespace wearstep {
namespace {

namespace po = boost::program_options;
using namespace case_schema;

// ---- text helpers ----------------------------------------------------------------------

std::string_view trim(std::string_view s) {
  const auto is_space = [](char ch) { return ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n'; };
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// from_chars refuses a leading '+'; accept one, but not "+-1".
std::string_view strip_plus(std::string_view s) {
  if (s.size() > 1 && s[0] == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);
  return s;
}

// Whole text as a number of type T: errc{} on success, invalid_argument when the text is not
// one, result_out_of_range when it does not fit T.
template <class T>
std::errc parse_number(std::string_view text, T& out) {
  text = strip_plus(text);
  if (text.empty()) return std::errc::invalid_argument;
  const char* end = text.data() + text.size();
  const auto res = std::from_chars(text.data(), end, out);
  return res.ptr == end ? res.ec : std::errc::invalid_argument;
}

// Why a string value cannot be stored in (and read back from) an INI line, or "" if it can:
// the parser cuts at '#', trims the ends and reads one line.
std::string_view text_problem(std::string_view s) {
  if (s.empty()) return "is empty";
  if (s != trim(s)) return "starts or ends with white space";
  for (const char ch : s) {
    if (ch == '#') return "contains '#' (starts a comment)";
    if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) return "contains a control character";
  }
  return {};
}

std::string unit_suffix(const KeySpec& spec) {
  return spec.unit == "-" ? std::string{} : " (" + std::string(spec.unit) + ")";
}

bool in_range(double v, const Range& r) {
  const bool lower_ok = r.lower.inclusive ? v >= r.lower.value : v > r.lower.value;
  const bool upper_ok = r.upper.inclusive ? v <= r.upper.value : v < r.upper.value;
  return lower_ok && upper_ok;
}

// ---- suggestions for unknown keys ------------------------------------------------------

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& ch : out) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return out;
}

// Optimal string alignment distance: Levenshtein plus adjacent transpositions, so the common
// typo "hieght" is one edit from "height".
std::size_t edit_distance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[n][m];
}

// The schema key an unknown key was most likely meant to be, or "" when none is close.
std::string_view suggest_key(std::string_view unknown) {
  const std::string typed = lower(unknown);
  const auto [typed_section, typed_leaf] = split_key(typed);
  std::string_view best;
  std::size_t best_score = std::numeric_limits<std::size_t>::max();
  for (const KeySpec& spec : keys()) {
    const auto [section, leaf] = split_key(spec.key);
    std::size_t score = edit_distance(typed, spec.key);
    // Right key in the wrong section, or the unit suffix left off ("blade.height").
    const bool same_leaf = typed_leaf == leaf;
    const bool leaf_prefix = typed_section == section && !typed_leaf.empty() &&
                             leaf.size() > typed_leaf.size() && leaf.starts_with(typed_leaf) &&
                             leaf[typed_leaf.size()] == '_';
    if (same_leaf || leaf_prefix) score = std::min<std::size_t>(score, 1);
    if (score < best_score) {
      best_score = score;
      best = spec.key;
    }
  }
  const std::size_t tolerance = 2 + typed.size() / 8;
  return best_score <= tolerance ? best : std::string_view{};
}

std::string unknown_key_message(std::string_view where, std::string_view key) {
  std::string msg = std::string(where) + ": unknown key '" + std::string(key) + "'";
  const std::string_view guess = suggest_key(key);
  if (!guess.empty()) msg += " (did you mean '" + std::string(guess) + "'?)";
  return msg;
}

// ---- assignment -------------------------------------------------------------------------

// A key's text and where it came from ("cases/mini.ini" or "--set blade.rpm=50").
struct Assignment {
  std::string text;
  std::string origin;
};

[[noreturn]] void refuse(const std::string& message) { throw CaseError(message); }

// `allowed` lists the accepted values separated by '|'.
bool is_allowed(std::string_view allowed, std::string_view text) {
  while (true) {
    const std::size_t bar = allowed.find('|');
    if (allowed.substr(0, bar) == text) return true;
    if (bar == std::string_view::npos) return false;
    allowed.remove_prefix(bar + 1);
  }
}

void assign(const KeySpec& spec, const Assignment& a, Case& c) {
  const std::string key(spec.key);
  const std::string shown = key + " = '" + a.text + "'";
  if (const auto* f = std::get_if<StringField>(&spec.field)) {
    if (const std::string_view problem = text_problem(a.text); !problem.empty()) {
      refuse(a.origin + ": " + shown + " " + std::string(problem));
    }
    if (!spec.allowed.empty() && !is_allowed(spec.allowed, a.text)) {
      refuse(a.origin + ": " + shown + " is not supported: " + std::string(spec.refusal) +
             " (allowed: " + std::string(spec.allowed) + ")");
    }
    (*f)(c) = a.text;
    return;
  }

  const auto out_of_range = [&] {
    refuse(a.origin + ": " + key + " = " + a.text + " is out of range: must be " +
           range_text(spec.range) + unit_suffix(spec));
  };
  const auto check_parsed = [&](std::errc ec, std::string_view kind, std::string_view storage) {
    if (ec == std::errc::result_out_of_range) {
      refuse(a.origin + ": " + shown + " does not fit in " + std::string(storage));
    }
    if (ec != std::errc{}) {
      refuse(a.origin + ": " + shown + " is not " + std::string(kind) + unit_suffix(spec));
    }
  };
  if (const auto* f = std::get_if<DoubleField>(&spec.field)) {
    double v = 0.0;
    check_parsed(parse_number(a.text, v), "a number", "a double");
    if (!std::isfinite(v)) refuse(a.origin + ": " + shown + " is not a finite number");
    if (!in_range(v, spec.range)) out_of_range();
    (*f)(c) = v;
  } else if (const auto* f = std::get_if<Int64Field>(&spec.field)) {
    std::int64_t v = 0;
    check_parsed(parse_number(a.text, v), "an integer", "a 64-bit integer");
    if (!in_range(static_cast<double>(v), spec.range)) out_of_range();
    (*f)(c) = v;
  } else {
    std::uint64_t v = 0;
    check_parsed(parse_number(a.text, v), "an integer >= 0", "a 64-bit unsigned integer");
    (*std::get<UInt64Field>(spec.field))(c) = v;
  }
}

// Checks between keys, after each key passed its own range.
void check_consistency(const Case& c, const std::string& where) {
  const auto f = format_double;
  const double D = c.bowl.diameter_m;
  const ParticleSpec& p = c.particles;
  if (p.d_min_m > p.d_max_m) {
    refuse(where + ": particles.d_min_m = " + f(p.d_min_m) +
           " is larger than particles.d_max_m = " + f(p.d_max_m) +
           ": the diameter range must have d_min_m <= d_max_m");
  }
  const auto ordered = [&](double lo, double hi, const char* lo_key, const char* hi_key) {
    if (lo > hi)
      refuse(where + ": " + lo_key + " = " + f(lo) + " is larger than " + hi_key + " = " + f(hi) +
             ": the range must have min <= max");
  };
  ordered(p.blockiness_min, p.blockiness_max, "particles.blockiness_min", "particles.blockiness_max");
  ordered(p.aspect_b_min, p.aspect_b_max, "particles.aspect_b_min", "particles.aspect_b_max");
  ordered(p.aspect_c_min, p.aspect_c_max, "particles.aspect_c_min", "particles.aspect_c_max");
  if (c.bowl.half() && p.count < 2) {
    refuse(where + ": bowl.symmetry = half simulates half of particles.count = " + std::to_string(p.count) +
           ": at least 2 are needed");
  }
  // Each law has its own coefficient, in its own unit: one given for the other law is a mistake
  // (a literature alpha converts, docs/physics.md section 7).
  if (c.wear.law == "per_area" && c.wear.alpha_m_per_W > 0.0) {
    refuse(where + ": wear.alpha_m_per_W = " + f(c.wear.alpha_m_per_W) + " m/W is the per-triangle law's "
           "coefficient, but wear.law = per_area: give wear.alpha_m3_per_W (alpha_A = alpha x the mean triangle "
           "area) or 0 to calibrate");
  }
  if (c.wear.law == "per_triangle" && c.wear.alpha_m3_per_W > 0.0) {
    refuse(where + ": wear.alpha_m3_per_W = " + f(c.wear.alpha_m3_per_W) + " m^3/W is the per-area law's "
           "coefficient, but wear.law = per_triangle: set wear.law = per_area, or give wear.alpha_m_per_W");
  }
  if (c.time.proxy_settle_s > c.time.settle_s) {
    refuse(where + ": time.proxy_settle_s = " + f(c.time.proxy_settle_s) + " s is longer than time.settle_s = " +
           f(c.time.settle_s) + " s: the bounding-sphere settle is the first part of the settle; allowed: "
           "proxy_settle_s <= settle_s");
  }
  // A quarter of the bowl leaves room for the blade and several particles across the radius.
  if (p.d_max_m >= D / 4) {
    const std::string what =
        p.d_max_m >= D ? "particles larger than the bowl" : "particles too large for the bowl";
    refuse(where + ": " + what + ": particles.d_max_m = " + f(p.d_max_m) +
           " m with bowl.diameter_m = " + f(D) + " m; allowed: d_max_m < bowl.diameter_m / 4 = " +
           f(D / 4) + " m");
  }
  const BladeSpec& b = c.blade;
  if (2 * b.wall_clearance_m >= D) {
    refuse(where + ": blade.wall_clearance_m = " + f(b.wall_clearance_m) +
           " m leaves no blade: allowed: 2 * wall_clearance_m < bowl.diameter_m = " + f(D) + " m");
  }
  if (b.thickness_m >= D) {
    refuse(where + ": blade.thickness_m = " + f(b.thickness_m) +
           " m does not fit: allowed: thickness_m < bowl.diameter_m = " + f(D) + " m");
  }
  // The blade is a box, so its corners reach further out than its tip centre lines.
  const double R = D / 2;
  const double tip_m = R - b.wall_clearance_m;
  const double corner_m = std::hypot(tip_m, b.thickness_m / 2);
  if (corner_m >= R) {
    refuse(where + ": blade corners outside the bowl: blade.thickness_m = " + f(b.thickness_m) +
           " m with blade.wall_clearance_m = " + f(b.wall_clearance_m) +
           " m puts the corners at radius " + f(corner_m) + " m >= bowl radius " + f(R) +
           " m; allowed: thickness_m < 2 * sqrt(R^2 - (R - wall_clearance_m)^2) = " +
           f(2 * std::sqrt(R * R - tip_m * tip_m)) + " m");
  }
}

// Reads "section.key = value" lines with Boost's config-file parser (it handles sections,
// comments and white space) and does everything else itself: unregistered keys get a
// suggestion, duplicates are refused, and each value remembers where it came from.
Case parse_case_stream(std::istream& in, const std::string& source,
                       const std::vector<std::string>& overrides) {
  const std::string where = source.empty() ? std::string("<case text>") : source;

  po::options_description description;
  for (const KeySpec& spec : keys()) {
    description.add_options()(std::string(spec.key).c_str(), po::value<std::string>());
  }
  const po::parsed_options parsed = [&] {
    try {
      return po::parse_config_file(in, description, /*allow_unregistered=*/true);
    } catch (const po::error& e) {
      refuse(where + ": " + e.what());
    }
  }();
  if (in.bad()) refuse(where + ": read error");

  std::vector<std::optional<Assignment>> values(keys().size());
  const auto slot = [&](const KeySpec* spec) -> auto& { return values[spec - keys().data()]; };

  for (const po::option& option : parsed.options) {
    const KeySpec* spec = option.unregistered ? nullptr : find_key(option.string_key);
    if (spec == nullptr) refuse(unknown_key_message(where, option.string_key));
    auto& value = slot(spec);
    if (value) refuse(where + ": key '" + option.string_key + "' is given more than once");
    value = Assignment{option.value.empty() ? std::string{} : option.value.front(), where};
  }

  std::vector<const KeySpec*> overridden;
  for (const std::string& text : overrides) {
    const std::string origin = "--set " + text;
    const auto eq = text.find('=');
    const std::string_view key =
        eq == std::string::npos ? std::string_view{} : trim(std::string_view(text).substr(0, eq));
    const auto dot = key.find('.');
    if (dot == std::string_view::npos || dot == 0 || dot + 1 == key.size()) {
      refuse(origin + ": malformed override: expected section.key=value");
    }
    const KeySpec* spec = find_key(key);
    if (spec == nullptr) refuse(unknown_key_message(origin, key));
    if (std::ranges::find(overridden, spec) != overridden.end()) {
      refuse(origin + ": key '" + std::string(key) + "' is overridden more than once");
    }
    overridden.push_back(spec);
    slot(spec) = Assignment{std::string(trim(std::string_view(text).substr(eq + 1))), origin};
  }

  Case c;
  for (const KeySpec& spec : keys()) {
    const auto& value = slot(&spec);
    if (value) {
      assign(spec, *value, c);
    } else if (spec.required) {
      std::string what(spec.description);
      if (spec.unit != "-") what += ", " + std::string(spec.unit);
      refuse(where + ": missing required key '" + std::string(spec.key) + "' (" + what + ")");
    }
  }
  check_consistency(c, where);
  c.source = source;
  return c;
}


}  // namespace

Case read_case_file(const std::string& path, const std::vector<std::string>& overrides) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) refuse(path + ": is a directory, not a case file");
  std::ifstream in(path);
  if (!in) refuse(path + ": cannot open case file");
  return parse_case_stream(in, path, overrides);
}

Case parse_case_text(const std::string& text, const std::string& source,
                     const std::vector<std::string>& overrides) {
  std::istringstream in(text);
  return parse_case_stream(in, source, overrides);
}

std::string case_to_ini(const Case& c) {
  Case copy = c;  // the accessors take a mutable Case
  std::string out = "# wearstep case, resolved: every key of the schema\n";
  std::string_view section;
  for (const KeySpec& spec : keys()) {
    const auto [key_section, leaf] = split_key(spec.key);
    if (key_section != section) {
      section = key_section;
      out += "\n[" + std::string(section) + "]\n";
    }
    const std::string value = value_text(spec, copy);
    // A string that the parser would cut or trim cannot round-trip: refuse rather than corrupt.
    if (std::holds_alternative<StringField>(spec.field)) {
      if (const std::string_view problem = text_problem(value); !problem.empty()) {
        refuse("case_to_ini: " + std::string(spec.key) + " = '" + value + "' " +
               std::string(problem));
      }
    }
    out += "# " + std::string(spec.description);
    out += spec.unit == "-" ? std::string("\n") : " [" + std::string(spec.unit) + "]\n";
    out += std::string(leaf) + " = " + value + "\n";
  }
  return out;
}

}  // namespace wearstep
