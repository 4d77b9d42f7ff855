// Writing checkpoints: the schema walked by a Writer into a temporary file beside the target,
// large arrays deflated chunk by chunk in parallel, then flushed to disk and published under
// the target's name in one step.
#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <system_error>
#include <vector>

#include "checkpoint_schema.hpp"
#include "hdf5_handles.hpp"
#include "state_consistency.hpp"
#include "wearstep/io/checkpoint.hpp"
#include "wearstep/io/checkpoint_descriptions.hpp"

namespace wearstep {
namespace {

namespace fs = std::filesystem;
using namespace checkpoint_io;

// Arrays at least this long are chunked, shuffled and deflated; smaller ones stay contiguous
// (a filter pipeline costs more than it saves on a few kilobytes).
constexpr hsize_t compress_min_elements = 4096;
constexpr hsize_t chunk_target_elements = hsize_t{1} << 17;  // 1 MiB of float64 per chunk
// Random-looking mantissas barely compress past level 1, so higher levels only cost time.
constexpr unsigned deflate_level = 1;

Handle fixed_string_type(const Io& io, std::size_t bytes) {
  Handle type = io.open(H5Tcopy(H5T_C_S1), H5Tclose, "cannot create a string type");
  io.check(H5Tset_size(type.get(), bytes), "cannot size a string type");
  io.check(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), "cannot set string padding");
  io.check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "cannot set string character set");
  return type;
}

// Fixed-length, NUL-padded scalar string; an empty string is one NUL (HDF5 has no size 0).
void write_text(const Io& io, hid_t loc, const char* name, const std::string& text, bool attribute) {
  const std::string buffer = text.empty() ? std::string(1, '\0') : text;
  const Handle type = fixed_string_type(io, buffer.size());
  const Handle space = io.open(H5Screate(H5S_SCALAR), H5Sclose, "cannot create a scalar dataspace");
  if (attribute) {
    const Handle a = io.open(H5Acreate2(loc, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                             std::string("cannot create attribute ") + name);
    io.check(H5Awrite(a.get(), type.get(), buffer.data()), std::string("cannot write attribute ") + name);
  } else {
    const Handle d = io.open(H5Dcreate2(loc, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                             H5Dclose, std::string("cannot create dataset ") + name);
    io.check(H5Dwrite(d.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()),
             std::string("cannot write dataset ") + name);
  }
}

bool deflate_available() { return H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0; }

// Writes a chunked dataset with the shuffle and deflate filters by compressing its chunks in
// parallel (HDF5 runs a filter pipeline on one thread) and handing them to H5Dwrite_chunk: each
// chunk is shuffled by element size, the edge chunk padded with zeros (the fill value), then
// deflated as a zlib stream, which HDF5's deflate filter (and any HDF5 reader) decodes as usual.
// The stream uses zlib's run-length strategy: after the shuffle, what deflate can shrink in
// doubles is runs of equal bytes, which the run-length matcher finds without the default
// matcher's longer search. Chunks are compressed independently, so the file does not depend on
// the thread count. Little-endian hosts only (memory order = file order).
template <class T>
void write_chunks_in_parallel(const Io& io, hid_t dataset, const char* name, const T* data, hsize_t rows,
                              hsize_t width, hsize_t chunk_rows) {
  const hsize_t n_chunks = (rows + chunk_rows - 1) / chunk_rows;
  const std::size_t elem = sizeof(T);
  const std::size_t chunk_elements = static_cast<std::size_t>(chunk_rows * width);
  const std::size_t chunk_bytes = chunk_elements * elem;
  std::vector<std::vector<unsigned char>> packed(static_cast<std::size_t>(n_chunks));
  int failed = 0;
#pragma omp parallel for schedule(dynamic, 1) reduction(max : failed)
  for (hsize_t c = 0; c < n_chunks; ++c) {
    const hsize_t r0 = c * chunk_rows;
    const std::size_t valid = static_cast<std::size_t>(std::min(chunk_rows, rows - r0) * width);
    const auto* src = reinterpret_cast<const unsigned char*>(data + r0 * width);
    std::vector<unsigned char> shuffled(chunk_bytes, 0);
    for (std::size_t i = 0; i < valid; ++i)
      for (std::size_t b = 0; b < elem; ++b) shuffled[b * chunk_elements + i] = src[i * elem + b];
    std::vector<unsigned char>& out = packed[static_cast<std::size_t>(c)];
    z_stream z{};
    if (deflateInit2(&z, static_cast<int>(deflate_level), Z_DEFLATED, 15, 8, Z_RLE) != Z_OK) {
      failed = 1;
      continue;
    }
    out.resize(deflateBound(&z, static_cast<uLong>(chunk_bytes)));
    z.next_in = shuffled.data();
    z.avail_in = static_cast<uInt>(chunk_bytes);
    z.next_out = out.data();
    z.avail_out = static_cast<uInt>(out.size());
    if (deflate(&z, Z_FINISH) != Z_STREAM_END) failed = 1;
    out.resize(out.size() - z.avail_out);
    deflateEnd(&z);
  }
  if (failed) io.fail(std::string("cannot compress dataset ") + name + " (zlib failed)");
  for (hsize_t c = 0; c < n_chunks; ++c) {
    const hsize_t offset[2] = {c * chunk_rows, 0};
    const std::vector<unsigned char>& out = packed[static_cast<std::size_t>(c)];
    io.check(H5Dwrite_chunk(dataset, H5P_DEFAULT, 0, offset, out.size(), out.data()),
             std::string("cannot write a chunk of dataset ") + name);
  }
}

// rows x cols array (cols == 0: 1-D of length rows). Zero rows is a valid, empty dataset.
template <class T>
void write_array(const Io& io, hid_t file, const char* name, const T* data, hsize_t rows, hsize_t cols) {
  const int rank = cols == 0 ? 1 : 2;
  const hsize_t width = std::max<hsize_t>(cols, 1);
  const hsize_t dims[2] = {rows, width};
  const Handle space =
      io.open(H5Screate_simple(rank, dims, nullptr), H5Sclose, std::string("cannot create dataspace for ") + name);
  const Handle dcpl = io.open(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "cannot create dataset properties");
  const hsize_t elements = rows * width;
  const bool compressed = elements >= compress_min_elements && deflate_available();
  const hsize_t chunk[2] = {std::min(rows, std::max<hsize_t>(1, chunk_target_elements / width)), width};
  if (compressed) {
    io.check(H5Pset_chunk(dcpl.get(), rank, chunk), std::string("cannot set chunking for ") + name);
    // Shuffle groups the exponent bytes of neighbouring values, which is what deflate can shrink.
    io.check(H5Pset_shuffle(dcpl.get()), std::string("cannot set shuffle for ") + name);
    io.check(H5Pset_deflate(dcpl.get(), deflate_level), std::string("cannot set deflate for ") + name);
  }
  const Handle d = io.open(H5Dcreate2(file, name, Dtype<T>::file(), space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                           H5Dclose, std::string("cannot create dataset ") + name);
  if (compressed && std::endian::native == std::endian::little)
    write_chunks_in_parallel(io, d.get(), name, data, rows, width, chunk[0]);
  else if (elements > 0)
    io.check(H5Dwrite(d.get(), Dtype<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
             std::string("cannot write dataset ") + name);
}

class Writer {
 public:
  Writer(const Io& io, hid_t file) : io_(io), file_(file) {}

  void group(const char* path) {
    io_.open(H5Gcreate2(file_, path, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
             std::string("cannot create group ") + path);
  }
  template <class T>
  void array(const char* path, const std::vector<T>& v, const char* tag) {
    rows_[tag] = v.size();
    write_array(io_, file_, path, v.data(), v.size(), 0);
  }
  // Written in full (zeros when the state leaves it empty), so a file always has it.
  template <class T>
  void optional_array(const char* path, const std::vector<T>& v, const char* tag, int) {
    const std::vector<T> zeros(v.empty() ? rows_[tag] : 0, zero_of<T>());
    const std::vector<T>& out = v.empty() ? zeros : v;
    if constexpr (is_vec<T>)
      vecs(path, out, tag);
    else
      array(path, out, tag);
  }
  template <class E>
  void vecs(const char* path, const std::vector<E>& v, const char* tag) {
    rows_[tag] = v.size();
    constexpr int n = E::RowsAtCompileTime;
    std::vector<double> flat(n * v.size());
    for (std::size_t i = 0; i < v.size(); ++i)
      for (int c = 0; c < n; ++c) flat[n * i + static_cast<std::size_t>(c)] = v[i][c];
    write_array(io_, file_, path, flat.data(), v.size(), n);
  }
  template <class M>
  void matrix(const char* path, const M& m, const char*) {  // row-major, so data() is the n x 3 layout
    write_array(io_, file_, path, m.data(), static_cast<hsize_t>(m.rows()), 3);
  }
  template <class T>
  void scalar(const char* path, const T& value) {
    const Handle space = io_.open(H5Screate(H5S_SCALAR), H5Sclose, "cannot create a scalar dataspace");
    const Handle d =
        io_.open(H5Dcreate2(file_, path, Dtype<T>::file(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                 H5Dclose, std::string("cannot create dataset ") + path);
    io_.check(H5Dwrite(d.get(), Dtype<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &value),
              std::string("cannot write dataset ") + path);
  }
  template <class T>
  void optional_scalar(const char* path, const T& value, int) {
    scalar(path, value);
  }
  void text(const char* path, const std::string& s) { write_text(io_, file_, path, s, false); }
  void optional_text(const char* path, const std::string& s, int) { text(path, s); }

 private:
  const Io& io_;
  hid_t file_;
  std::map<std::string, std::size_t> rows_;  // rows of each tag written so far
};

// The attributes `units` and `description` on every dataset of the schema; a dataset without a
// row in src/io/checkpoint_descriptions.cpp is refused.
void write_descriptions(const Io& io, hid_t file) {
  for (const std::string& path : checkpoint_dataset_paths()) {
    const DatasetDescription* d = find_dataset_description(path);
    if (d == nullptr) io.fail("dataset " + path + " has no units and description (src/io/checkpoint_descriptions.cpp)");
    const Handle dataset = io.open(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose, "cannot open dataset " + path);
    write_text(io, dataset.get(), "units", std::string(d->units), true);
    write_text(io, dataset.get(), "description", std::string(d->description), true);
  }
}

void write_file(const Io& io, const std::string& temp_path, const State& s, const std::string& content_hash) {
  const Handle fapl = file_access_properties(io);
  Handle file = io.open(H5Fcreate(temp_path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose,
                        "cannot create temporary file '" + temp_path + "'");
  write_text(io, file.get(), "format", checkpoint_format_name, true);
  {
    const std::int32_t version = checkpoint_format_version;
    const Handle space = io.open(H5Screate(H5S_SCALAR), H5Sclose, "cannot create a scalar dataspace");
    const Handle a =
        io.open(H5Acreate2(file.get(), "format_version", H5T_STD_I32LE, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose, "cannot create attribute format_version");
    io.check(H5Awrite(a.get(), H5T_NATIVE_INT32, &version), "cannot write attribute format_version");
  }
  write_text(io, file.get(), "content_hash", content_hash, true);
  Writer writer(io, file.get());
  walk_trajectory(s, writer);
  walk_provenance(s, writer);
  write_descriptions(io, file.get());
  io.check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "cannot flush temporary file '" + temp_path + "'");
  // Closing is where HDF5 writes the last metadata, so its result matters.
  io.check(H5Fclose(file.release()), "cannot close temporary file '" + temp_path + "'");
}

void sync_to_disk(const Io& io, const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) io.fail("cannot reopen temporary file '" + path + "': " + errno_message(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) io.fail("cannot flush temporary file '" + path + "' to disk: " + errno_message(err));
}

// Best effort: makes the rename durable; some file systems cannot fsync a directory.
void sync_directory(const fs::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

std::string exists_message(const std::string& path) {
  return "checkpoint '" + path + "' exists; use --force to overwrite";
}

void publish(const Io& io, const std::string& temp_path, const std::string& path, bool overwrite) {
  if (!overwrite) {
    // link() refuses an existing target, so a file that appeared while we wrote survives.
    if (::link(temp_path.c_str(), path.c_str()) == 0) {
      ::unlink(temp_path.c_str());
      return;
    }
    if (errno == EEXIST) throw Error(exists_message(path));
    // No hard links on this file system: fall back to rename (the check above still held).
  }
  if (std::rename(temp_path.c_str(), path.c_str()) != 0)
    io.fail("cannot rename '" + temp_path + "' onto it: " + errno_message(errno));
}

}  // namespace

void write_checkpoint(const std::string& path, const State& state, bool overwrite) {
  std::error_code ec;
  if (!overwrite && fs::exists(fs::symlink_status(path, ec))) throw Error(exists_message(path));
  const Io io{path, false, 0};
  if (const auto problem = find_inconsistency(state)) io.fail("inconsistent state: " + *problem);
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::is_directory(parent, ec)) io.fail("directory '" + parent.string() + "' does not exist");

  const std::string content_hash = state_content_hash(state);
  const std::string temp_path = path + ".tmp." + std::to_string(::getpid());
  silence_hdf5_errors();
  try {
    write_file(io, temp_path, state, content_hash);
    sync_to_disk(io, temp_path);
    publish(io, temp_path, path, overwrite);
  } catch (...) {
    fs::remove(temp_path, ec);
    throw;
  }
  sync_directory(parent);
}

}  // namespace wearstep
