// VTK XML PolyData (.vtp): the arrays appended raw after the XML, each compressed the way VTK's
// vtkZLibDataCompressor does (a UInt64 header: block count, block size, size of a partial last
// block or 0, then each block's compressed size; then the zlib blocks).
#include <zlib.h>

#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "wearstep/core/error.hpp"
#include "wearstep/io/export.hpp"

namespace wearstep {
namespace {

static_assert(std::endian::native == std::endian::little, "the .vtp writer declares LittleEndian");

constexpr std::size_t block_bytes = std::size_t{1} << 16;
// Doubles barely compress past level 1; higher levels only cost time.
constexpr int zlib_level = 1;

// The appended section being built, and the XML that points into it.
class Appended {
 public:
  // Adds the bytes of one array; returns its offset for the DataArray's offset attribute.
  std::size_t add(const void* data, std::size_t bytes, const std::string& path) {
    const std::size_t offset = blob_.size();
    const std::size_t n_blocks = (bytes + block_bytes - 1) / block_bytes;
    std::vector<std::uint64_t> header{n_blocks, block_bytes, bytes % block_bytes};
    std::vector<unsigned char> packed;
    const auto* src = static_cast<const unsigned char*>(data);
    for (std::size_t b = 0; b < n_blocks; ++b) {
      const std::size_t in = std::min(block_bytes, bytes - b * block_bytes);
      uLongf out = compressBound(static_cast<uLong>(in));
      const std::size_t at = packed.size();
      packed.resize(at + out);
      if (compress2(packed.data() + at, &out, src + b * block_bytes, static_cast<uLong>(in), zlib_level) != Z_OK)
        throw Error("cannot write " + path + ": zlib failed");
      packed.resize(at + out);
      header.push_back(out);
    }
    append(header.data(), header.size() * sizeof(std::uint64_t));
    append(packed.data(), packed.size());
    return offset;
  }
  const std::string& bytes() const { return blob_; }

 private:
  void append(const void* p, std::size_t n) { blob_.append(static_cast<const char*>(p), n); }
  std::string blob_;
};

std::string data_array(Appended& a, const std::string& path, const std::string& name, int components,
                       const std::vector<double>& values, bool integer) {
  std::size_t offset;
  if (integer) {
    std::vector<std::int64_t> ints(values.begin(), values.end());
    offset = a.add(ints.data(), ints.size() * sizeof(std::int64_t), path);
  } else {
    offset = a.add(values.data(), values.size() * sizeof(double), path);
  }
  const std::size_t tuples = components > 0 ? values.size() / static_cast<std::size_t>(components) : 0;
  std::string x = "<DataArray type=\"" + std::string(integer ? "Int64" : "Float64") + "\"";
  if (!name.empty()) x += " Name=\"" + name + "\"";
  x += " NumberOfComponents=\"" + std::to_string(components) + "\" NumberOfTuples=\"" + std::to_string(tuples) +
       "\" format=\"appended\" offset=\"" + std::to_string(offset) + "\"/>\n";
  return x;
}

std::string int_array(Appended& a, const std::string& path, const std::string& name, const std::vector<std::int64_t>& v) {
  const std::size_t offset = a.add(v.data(), v.size() * sizeof(std::int64_t), path);
  return "<DataArray type=\"Int64\" Name=\"" + name + "\" NumberOfComponents=\"1\" NumberOfTuples=\"" +
         std::to_string(v.size()) + "\" format=\"appended\" offset=\"" + std::to_string(offset) + "\"/>\n";
}

}  // namespace

void write_vtp(const std::string& path, const ExportMesh& mesh, const ExportStamp& stamp) {
  Appended a;
  std::string xml =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\">\n<PolyData>\n<FieldData>\n";
  xml += data_array(a, path, "time_s", 1, {stamp.time_s}, false);
  xml += data_array(a, path, "step_index", 1, {static_cast<double>(stamp.step_index)}, true);
  xml += data_array(a, path, "window_fraction", 1, {stamp.window_fraction}, false);
  xml += data_array(a, path, "blade_angle_rad", 1, {stamp.blade_angle_rad}, false);
  xml += "</FieldData>\n";
  const std::size_t n_cells = mesh.cell_count();
  const bool verts = mesh.nodes_per_cell == 1;
  xml += "<Piece NumberOfPoints=\"" + std::to_string(mesh.point_count()) + "\" NumberOfVerts=\"" +
         std::to_string(verts ? n_cells : 0) + "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"" +
         std::to_string(verts ? 0 : n_cells) + "\">\n";
  auto section = [&](const char* tag, const std::vector<ExportArray>& arrays) {
    xml += std::string("<") + tag + ">\n";
    for (const ExportArray& f : arrays) xml += data_array(a, path, f.name, f.components, f.values, f.integer);
    xml += std::string("</") + tag + ">\n";
  };
  section("PointData", mesh.point_data);
  section("CellData", mesh.cell_data);
  xml += "<Points>\n" + data_array(a, path, "points_m", 3, mesh.points_m, false) + "</Points>\n";
  std::vector<std::int64_t> offsets(n_cells);
  for (std::size_t c = 0; c < n_cells; ++c) offsets[c] = static_cast<std::int64_t>((c + 1) * static_cast<std::size_t>(mesh.nodes_per_cell));
  const char* cell_tag = verts ? "Verts" : "Polys";
  xml += std::string("<") + cell_tag + ">\n" + int_array(a, path, "connectivity", mesh.cells) +
         int_array(a, path, "offsets", offsets) + "</" + cell_tag + ">\n";
  xml += "</Piece>\n</PolyData>\n<AppendedData encoding=\"raw\">\n_";
  std::ofstream o(path, std::ios::binary);
  if (!o) throw Error("cannot write " + path);
  o << xml;
  o.write(a.bytes().data(), static_cast<std::streamsize>(a.bytes().size()));
  o << "\n</AppendedData>\n</VTKFile>\n";
  o.close();
  if (!o) throw Error("cannot write " + path);
}

}  // namespace wearstep
