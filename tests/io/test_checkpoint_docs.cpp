// The checkpoint's self-description: every dataset of the schema has units and a description
// (src/io/checkpoint_descriptions.cpp), a written file carries them as attributes, and
// docs/checkpoint.md lists exactly the schema's datasets with the same units and the code's
// format versions, so the page cannot go stale.
#include <hdf5.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "wearstep/io/checkpoint.hpp"
#include "wearstep/io/checkpoint_descriptions.hpp"

namespace fs = std::filesystem;

namespace {

// The tables of docs/checkpoint.md: dataset path (section heading + first column) -> unit column.
// Rows of a table without a unit column map to "(no unit column)". Escaped pipes (\|) are text.
std::map<std::string, std::string> documented_datasets(const std::string& markdown_path, std::vector<std::string>& duplicates) {
  std::ifstream in(markdown_path);
  REQUIRE(in);
  std::map<std::string, std::string> out;
  std::string line, group;
  std::vector<std::string> header;
  const std::regex heading("^#{2,3} (/[A-Za-z0-9_/]+)");
  auto cells_of = [](const std::string& row) {
    std::vector<std::string> cells;
    std::string cell;
    for (std::size_t i = 1; i < row.size(); ++i) {
      if (row[i] == '|' && row[i - 1] != '\\') {
        const auto a = cell.find_first_not_of(' '), b = cell.find_last_not_of(' ');
        cells.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
        cell.clear();
      } else {
        cell += row[i];
      }
    }
    return cells;
  };
  while (std::getline(in, line)) {
    std::smatch m;
    if (line.rfind("#", 0) == 0) {
      group = std::regex_search(line, m, heading) ? std::string(m[1]) : "";
      header.clear();
      continue;
    }
    if (line.rfind("|", 0) != 0) {
      header.clear();
      continue;
    }
    const auto cells = cells_of(line);
    if (header.empty()) {
      header = cells;
      continue;
    }
    if (cells.empty() || cells[0].find_first_not_of("-: ") == std::string::npos) continue;  // the rule under the header
    if (group.empty() || cells[0].size() < 3 || cells[0].front() != '`') continue;
    const std::string path = group + "/" + cells[0].substr(1, cells[0].size() - 2);
    std::string unit = "(no unit column)";
    for (std::size_t c = 0; c < header.size() && c < cells.size(); ++c)
      if (header[c] == "unit") unit = cells[c];
    if (!out.emplace(path, unit).second) duplicates.push_back(path);
  }
  return out;
}

std::string read_string_attribute(hid_t object, const char* name) {
  if (H5Aexists(object, name) <= 0) return "(missing)";
  const hid_t a = H5Aopen(object, name, H5P_DEFAULT);
  const hid_t type = H5Aget_type(a);
  std::string value(H5Tget_size(type), '\0');
  H5Aread(a, type, value.data());
  H5Tclose(type);
  H5Aclose(a);
  return value.substr(0, value.find('\0'));
}

}  // namespace

TEST_CASE("checkpoint datasets all have units and a description, written as attributes", "[checkpoint]") {
  const std::vector<std::string> paths = wearstep::checkpoint_dataset_paths();
  REQUIRE(paths.size() > 70);
  std::vector<std::string> undescribed;
  for (const std::string& p : paths) {
    const auto* d = wearstep::find_dataset_description(p);
    if (d == nullptr || d->units.empty() || d->description.empty()) undescribed.push_back(p);
  }
  INFO("datasets without units or description in src/io/checkpoint_descriptions.cpp: " << Catch::Detail::stringify(undescribed));
  CHECK(undescribed.empty());
  CHECK(wearstep::find_dataset_description("/particles/no_such_m") == nullptr);

  const fs::path file = fs::temp_directory_path() / ("wearstep-docs-" + std::to_string(::getpid()) + ".h5");
  wearstep::write_checkpoint(file.string(), wearstep::State{}, true);
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  std::vector<std::string> wrong;
  for (const std::string& p : paths) {
    const hid_t d = H5Dopen2(f, p.c_str(), H5P_DEFAULT);
    REQUIRE(d >= 0);
    const auto* expected = wearstep::find_dataset_description(p);
    if (expected == nullptr || read_string_attribute(d, "units") != expected->units ||
        read_string_attribute(d, "description") != expected->description)
      wrong.push_back(p + " (units '" + read_string_attribute(d, "units") + "')");
    H5Dclose(d);
  }
  H5Fclose(f);
  fs::remove(file);
  INFO("datasets whose attributes differ from the table: " << Catch::Detail::stringify(wrong));
  CHECK(wrong.empty());
  // The units the walk should find, spot-checked against the dataset names.
  CHECK(wearstep::find_dataset_description("/particles/v_m_s")->units == "m/s");
  CHECK(wearstep::find_dataset_description("/tally/shear_energy_J")->units == "J");
}

TEST_CASE("docs/checkpoint.md lists exactly the schema's datasets, their units and the format versions", "[checkpoint]") {
  const std::string doc = std::string(WEARSTEP_SOURCE_DIR) + "/docs/checkpoint.md";
  std::vector<std::string> duplicates;
  const auto documented = documented_datasets(doc, duplicates);
  CHECK(duplicates.empty());
  const std::vector<std::string> paths = wearstep::checkpoint_dataset_paths();
  const std::set<std::string> in_schema(paths.begin(), paths.end());
  std::vector<std::string> undocumented, stale, unit_differs;
  for (const std::string& p : paths) {
    const auto it = documented.find(p);
    if (it == documented.end()) {
      undocumented.push_back(p);
      continue;
    }
    const auto* d = wearstep::find_dataset_description(p);
    if (d == nullptr || it->second != d->units)
      unit_differs.push_back(p + ": page '" + it->second + "', attribute '" + (d ? std::string(d->units) : "none") + "'");
  }
  for (const auto& [p, unit] : documented)
    if (!in_schema.count(p)) stale.push_back(p);
  INFO("in the schema, not on the page: " << Catch::Detail::stringify(undocumented));
  INFO("on the page, not in the schema: " << Catch::Detail::stringify(stale));
  INFO("units differ: " << Catch::Detail::stringify(unit_differs));
  CHECK(undocumented.empty());
  CHECK(stale.empty());
  CHECK(unit_differs.empty());

  std::ifstream in(doc);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::smatch m;
  REQUIRE(std::regex_search(text, m, std::regex("Format version: \\*\\*([0-9]+)\\*\\*")));
  CHECK(std::stoi(m[1]) == wearstep::checkpoint_format_version);
  REQUIRE(std::regex_search(text, m, std::regex("versions\\s+([0-9]+) to ([0-9]+) are read")));
  CHECK(std::stoi(m[1]) == wearstep::checkpoint_format_oldest_readable);
  CHECK(std::stoi(m[2]) == wearstep::checkpoint_format_version);
  CHECK(text.find("schema version, 2") == std::string::npos);
}
