#pragma once
// Units and one-line descriptions of the checkpoint's datasets, written as the HDF5 attributes
// `units` and `description` on every dataset (what h5py and HDFView users read). Keyed by
// dataset path; the table is in src/io/checkpoint_descriptions.cpp and must name every dataset
// of the schema (tests/io/test_checkpoint_docs.cpp checks it, and docs/checkpoint.md with it).
#include <string>
#include <string_view>
#include <vector>

namespace wearstep {

struct DatasetDescription {
  std::string_view units;        // SI, as in the dataset's name; "1" for dimensionless numbers, "text" for strings
  std::string_view description;  // one line
};

// The description of the dataset at `path` (e.g. "/particles/x_m"), or nullptr if it has none.
const DatasetDescription* find_dataset_description(std::string_view path);

// Every dataset the checkpoint schema names (trajectory, then provenance), in schema order.
std::vector<std::string> checkpoint_dataset_paths();

}  // namespace wearstep
