// Reading checkpoints: format name and version first, then the schema walked by a Reader that
// checks each dataset's type, rank and row count before reading it, then the consistency of the
// whole state and its content hash. A file that fails any check is refused, never half read.
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <filesystem>
#include <new>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "checkpoint_schema.hpp"
#include "hdf5_handles.hpp"
#include "state_consistency.hpp"
#include "wearstep/io/checkpoint.hpp"

namespace wearstep {
namespace {

namespace fs = std::filesystem;
using namespace checkpoint_io;

// A dataset or an attribute: the two places HDF5 keeps values, read through one interface.
struct Holder {
  Handle handle;
  bool attribute = false;
  std::string label;  // "dataset /particles/x_m" or "attribute format"
};

Handle type_of(const Io& io, const Holder& h) {
  return io.open(h.attribute ? H5Aget_type(h.handle.get()) : H5Dget_type(h.handle.get()), H5Tclose,
                 "cannot read the type of " + h.label);
}
Handle space_of(const Io& io, const Holder& h) {
  return io.open(h.attribute ? H5Aget_space(h.handle.get()) : H5Dget_space(h.handle.get()), H5Sclose,
                 "cannot read the shape of " + h.label);
}
void read_into(const Io& io, const Holder& h, hid_t mem_type, void* buffer) {
  const herr_t rc = h.attribute ? H5Aread(h.handle.get(), mem_type, buffer)
                                : H5Dread(h.handle.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer);
  io.check(rc, "cannot read " + h.label + " (corrupted or truncated)");
}

void require_scalar(const Io& io, const Holder& h) {
  const Handle space = space_of(io, h);
  if (H5Sget_simple_extent_type(space.get()) != H5S_SCALAR) io.fail(h.label + " is not a scalar");
}

template <class T>
void require_type(const Io& io, const Holder& h) {
  const Handle type = type_of(io, h);
  if (H5Tequal(type.get(), Dtype<T>::file()) <= 0 && H5Tequal(type.get(), Dtype<T>::file_be()) <= 0)
    io.fail(h.label + " has type " + describe_type(type.get()) + ", expected " + Dtype<T>::name);
}

Holder open_attribute(const Io& io, hid_t file, const char* name) {
  const std::string label = std::string("attribute ") + name;
  return Holder{io.open(H5Aopen(file, name, H5P_DEFAULT), H5Aclose, "cannot open " + label), true, label};
}

// H5Lexists needs every parent to exist, so the path is checked one component at a time.
Holder open_dataset(const Io& io, hid_t file, const std::string& path) {
  const std::string label = "dataset " + path;
  for (std::size_t slash = path.find('/', 1); slash != std::string::npos; slash = path.find('/', slash + 1))
    if (H5Lexists(file, path.substr(0, slash).c_str(), H5P_DEFAULT) <= 0)
      io.fail("group " + path.substr(0, slash) + " missing");
  if (H5Lexists(file, path.c_str(), H5P_DEFAULT) <= 0) io.fail(label + " missing");
  return Holder{
      io.open(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose, label + " is not a dataset or cannot be opened"),
      false, label};
}

// Fixed-length (what we write) or variable-length (what h5py writes by default) scalar string.
std::string read_text(const Io& io, const Holder& h) {
  const Handle type = type_of(io, h);
  if (H5Tget_class(type.get()) != H5T_STRING)
    io.fail(h.label + " has type " + describe_type(type.get()) + ", expected string");
  require_scalar(io, h);
  const H5T_cset_t cset = H5Tget_cset(type.get());  // HDF5 does not convert between character sets
  const htri_t variable = H5Tis_variable_str(type.get());
  if (variable < 0 || cset < 0) io.fail("cannot read the type of " + h.label);
  Handle mem = io.open(H5Tcopy(H5T_C_S1), H5Tclose, "cannot create a string type");
  io.check(H5Tset_cset(mem.get(), cset), "cannot set string character set");
  if (variable > 0) {
    io.check(H5Tset_size(mem.get(), H5T_VARIABLE), "cannot size a string type");
    char* p = nullptr;
    read_into(io, h, mem.get(), &p);
    std::string out = p != nullptr ? std::string(p) : std::string();
    H5free_memory(p);
    return out;
  }
  const std::size_t size = H5Tget_size(type.get());
  if (size == 0 || size > io.max_elements(1)) io.fail(h.label + " has an implausible string length");
  io.check(H5Tset_size(mem.get(), size), "cannot size a string type");
  io.check(H5Tset_strpad(mem.get(), H5T_STR_NULLPAD), "cannot set string padding");
  std::string out(size, '\0');
  read_into(io, h, mem.get(), out.data());
  out.resize(out.find('\0') == std::string::npos ? size : out.find('\0'));
  return out;
}

class Reader {
 public:
  Reader(const Io& io, hid_t file, int version) : io_(io), file_(file), version_(version) {}

  void group(const char* path) {
    if (H5Lexists(file_, path, H5P_DEFAULT) <= 0) io_.fail(std::string("group ") + path + " missing");
    io_.open(H5Gopen2(file_, path, H5P_DEFAULT), H5Gclose, std::string(path) + " is not a group");
  }
  template <class T>
  void array(const char* path, std::vector<T>& out, const char* tag) {
    out = read_flat<T>(path, 0, tag);
  }
  // Absent from files older than format `since`: zeros, one per row of the tag.
  template <class T>
  void optional_array(const char* path, std::vector<T>& out, const char* tag, int since) {
    if (version_ >= since) {
      if constexpr (is_vec<T>)
        vecs(path, out, tag);
      else
        array(path, out, tag);
      return;
    }
    const RowCounts::Entry* e = counts_.find(tag);
    out.assign(e ? static_cast<std::size_t>(e->rows) : 0, zero_of<T>());
  }
  template <class T>
  void optional_scalar(const char* path, T& out, int since) {
    if (version_ >= since) scalar(path, out);
    else out = T{};
  }
  void optional_text(const char* path, std::string& out, int since) {
    if (version_ >= since) text(path, out);
    else out.clear();
  }
  template <class E>
  void vecs(const char* path, std::vector<E>& out, const char* tag) {
    constexpr int n = E::RowsAtCompileTime;
    const std::vector<double> flat = read_flat<double>(path, n, tag);
    out.resize(flat.size() / n);
    for (std::size_t i = 0; i < out.size(); ++i)
      for (int c = 0; c < n; ++c) out[i][c] = flat[n * i + static_cast<std::size_t>(c)];
  }
  template <class M>
  void matrix(const char* path, M& out, const char* tag) {
    const std::vector<typename M::Scalar> flat = read_flat<typename M::Scalar>(path, 3, tag);
    out.resize(static_cast<Eigen::Index>(flat.size() / 3), 3);
    std::copy(flat.begin(), flat.end(), out.data());
  }
  template <class T>
  void scalar(const char* path, T& out) {
    const Holder h = open_dataset(io_, file_, path);
    require_type<T>(io_, h);
    require_scalar(io_, h);
    read_into(io_, h, Dtype<T>::mem(), &out);
  }
  void text(const char* path, std::string& out) { out = read_text(io_, open_dataset(io_, file_, path)); }

 private:
  // rows x cols (cols == 0: 1-D), flattened row-major; rows must agree with the tag's count.
  template <class T>
  std::vector<T> read_flat(const char* path, hsize_t cols, const char* tag) {
    const Holder h = open_dataset(io_, file_, path);
    require_type<T>(io_, h);
    const int rank = cols == 0 ? 1 : 2;
    hsize_t dims[2] = {0, 0};
    {
      const Handle space = space_of(io_, h);
      const int ndims = H5Sget_simple_extent_ndims(space.get());
      if (H5Sget_simple_extent_type(space.get()) != H5S_SIMPLE || ndims != rank)
        io_.fail(h.label + " has rank " + std::to_string(std::max(ndims, 0)) + ", expected " + std::to_string(rank) +
                 (rank == 2 ? " (n x 3)" : ""));
      io_.check(H5Sget_simple_extent_dims(space.get(), dims, nullptr), "cannot read the shape of " + h.label);
    }
    if (rank == 2 && dims[1] != cols)
      io_.fail(h.label + " has " + std::to_string(dims[1]) + " columns, expected " + std::to_string(cols));
    const hsize_t rows = dims[0];
    if (const RowCounts::Entry* e = counts_.find(tag); e != nullptr && e->rows != rows)
      io_.fail("dataset " + RowCounts::mismatch(path, rows, *e));
    const hsize_t width = std::max<hsize_t>(cols, 1);
    if (rows > io_.max_elements(sizeof(T)) / width)
      io_.fail(h.label + " claims " + std::to_string(rows) + " rows, more than the file can hold");
    counts_.define(tag, rows, path);
    std::vector<T> out(rows * width);
    if (!out.empty()) read_into(io_, h, Dtype<T>::mem(), out.data());
    return out;
  }

  const Io& io_;
  hid_t file_;
  int version_;
  RowCounts counts_;
};

// Name and version first: nothing else in a foreign or newer file is trusted.
int check_format(const Io& io, hid_t file) {
  if (H5Aexists(file, "format") <= 0) io.fail("not a wearstep checkpoint (format attribute missing)");
  const Holder format = open_attribute(io, file, "format");
  {
    const Handle type = type_of(io, format);
    if (H5Tget_class(type.get()) != H5T_STRING) io.fail("not a wearstep checkpoint (format attribute is not a string)");
  }
  if (const std::string name = read_text(io, format); name != checkpoint_format_name)
    io.fail("not a wearstep checkpoint (format is '" + name + "', expected '" + checkpoint_format_name + "')");

  if (H5Aexists(file, "format_version") <= 0) io.fail("format_version attribute missing");
  const Holder version_attr = open_attribute(io, file, "format_version");
  {
    const Handle type = type_of(io, version_attr);
    if (H5Tget_class(type.get()) != H5T_INTEGER) io.fail("format_version attribute is not an integer");
  }
  require_scalar(io, version_attr);
  std::int64_t version = 0;  // any integer type converts; out-of-range values clamp, still refused
  read_into(io, version_attr, H5T_NATIVE_INT64, &version);
  const std::string supported = std::to_string(checkpoint_format_version);
  if (version > checkpoint_format_version)
    io.fail("format version " + std::to_string(version) + " is newer than this program supports (" + supported + ")");
  if (version < checkpoint_format_oldest_readable)
    io.fail("format version " + std::to_string(version) + " is not supported (this program reads versions " +
            std::to_string(checkpoint_format_oldest_readable) + " to " + supported + ")");
  return static_cast<int>(version);
}

// Before version 6 a warm start kept in particle b's frame was marked by length 2 (unit in a's),
// and its step had the same scale. Halving is exact, so the converted state searches from the
// same directions and gives the same bits. The file's content hash is checked before this: it
// covers the state as stored.
void convert_warm_start_frames(PairHistory& h) {
  h.warm_start_frame.assign(h.size(), 0);
  for (std::size_t k = 0; k < h.size(); ++k) {
    if (!(h.warm_start[k].squaredNorm() > 2.0)) continue;
    h.warm_start[k] *= 0.5;
    if (k < h.warm_start_step.size()) h.warm_start_step[k] *= 0.5;
    h.warm_start_frame[k] = 1;
  }
}

State read_file(const Io& io) {
  const Handle fapl = file_access_properties(io);
  const Handle file =
      io.open(H5Fopen(io.path.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose, "not an HDF5 file or truncated");
  const int version = check_format(io, file.get());
  State s;
  Reader reader(io, file.get(), version);
  walk_trajectory(s, reader);
  walk_provenance(s, reader);
  if (const auto problem = find_inconsistency(s)) io.fail(*problem);
  // Absent only if someone removed it after editing the file by hand (docs/checkpoint.md).
  if (H5Aexists(file.get(), "content_hash") > 0) {
    const std::string stored = read_text(io, open_attribute(io, file.get(), "content_hash"));
    if (stored != state_content_hash(s))
      io.fail("content hash mismatch: the data were altered or corrupted after writing");
  }
  if (version < 6) convert_warm_start_frames(s.pair_history);
  return s;
}

}  // namespace

State read_checkpoint(const std::string& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw Error("cannot read checkpoint '" + path + "': no such file");
  if (!fs::is_regular_file(status)) throw Error("cannot read checkpoint '" + path + "': not a regular file");
  if (::access(path.c_str(), R_OK) != 0) throw Error("cannot read checkpoint '" + path + "': " + errno_message(errno));
  const Io io{path, true, fs::file_size(path, ec)};
  if (ec) throw Error("cannot read checkpoint '" + path + "': " + ec.message());

  silence_hdf5_errors();
  try {
    return read_file(io);
  } catch (const std::bad_alloc&) {
    io.fail("out of memory while reading (corrupted sizes?)");
  } catch (const std::length_error&) {
    io.fail("an array is too large to read (corrupted sizes?)");
  }
}

}  // namespace wearstep
