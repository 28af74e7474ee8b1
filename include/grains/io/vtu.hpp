#pragma once
// VTK XML UnstructuredGrid snapshots of the primary spheres (ParaView: open the .vtu or the .pvd
// series; the Glyph filter with Sphere glyphs (radius 0.5), scale array "radius" and scale factor 2
// draws each sphere at its true size). File format: the VTK
// File Formats document, "XML File Formats" / "UnstructuredGrid" and "Collection" (pvd),
// https://docs.vtk.org/en/latest/design_documents/VTKFileFormats.html. ASCII data, 17 digits.
//
// One point per primary sphere, one VTK_VERTEX cell (type 1) per point, point data:
//   radius [m] (Float64), particle_id (owner body index, Int64), velocity [m/s] (Float64 x 3,
//   the sphere centre's velocity v_com + ω_world × (x_s - x_com)), force_magnitude [N] (Float64,
//   |F| of the owning body: the total force on the rigid body), and field data TimeValue [s].
#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <grains/io/csv.hpp>
#include <grains/io/safe_output.hpp>
#include <grains/state/body_arrays.hpp>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace grains::io {

namespace detail {
inline std::string xml_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}
}  // namespace detail

/// Throws std::invalid_argument when a sphere's owner is not a body of `bodies` (write_vtu's
/// check, before any text is composed).
inline void check_vtu_owners(const SphereArrays& spheres, const BodyArrays& bodies) {
  for (std::size_t s = 0; s < spheres.size(); ++s)
    if (spheres.owner[s] >= bodies.size())
      throw std::invalid_argument("grains::io::write_vtu: sphere " + std::to_string(s) +
                                  " has owner " + std::to_string(spheres.owner[s]) +
                                  " but there are " + std::to_string(bodies.size()) + " bodies");
}

/// The data arrays of a snapshot: radius, particle_id, velocity, force_magnitude, position,
/// connectivity, offsets, types, in the file's order.
inline constexpr std::size_t vtu_arrays = 8;

/// The lines of spheres [first, last) of `spheres` in each of the snapshot's arrays, into
/// lines[k] for array k (cleared first; their capacity is kept, so a writer that keeps them
/// allocates once), each line ending in '\n'; check_vtu_owners has passed. The lines of
/// consecutive ranges, joined array by array, are the whole range's: a snapshot can be composed in
/// pieces (by several ranks) and written by vtu_pieces. Appended to one string per array (to_chars,
/// no stream or temporary per number): a snapshot of a large scene is tens of MB of text.
inline void vtu_lines(std::span<std::string, vtu_arrays> lines, const SphereArrays& spheres,
                      const BodyArrays& bodies, std::size_t first, std::size_t last) {
  const std::size_t count = last > first ? last - first : 0;
  // About the bytes of a line of each array (a reserve, not a limit): a double and its separator
  // 24 (up to 25), an index 11, a type 2.
  constexpr std::size_t line_bytes[vtu_arrays] = {24, 11, 72, 24, 72, 11, 11, 2};
  for (std::size_t k = 0; k < vtu_arrays; ++k) {
    lines[k].clear();
    lines[k].reserve(line_bytes[k] * count);
  }
  std::string* out = nullptr;
  const auto f = [&](double v) { append_double(*out, v); };
  const auto u = [&](std::size_t v) {
    std::array<char, 24> buf{};
    out->append(buf.data(), std::to_chars(buf.data(), buf.data() + buf.size(), v).ptr);
  };
  // One array's lines: line(s) appends sphere s's values.
  const auto array = [&](std::size_t k, auto&& line) {
    out = &lines[k];
    for (std::size_t s = first; s < last; ++s) {
      line(s);
      *out += '\n';
    }
  };
  array(0, [&](std::size_t s) { f(spheres.radius[s]); });
  array(1, [&](std::size_t s) { u(spheres.owner[s]); });
  array(2, [&](std::size_t s) {
    const std::size_t b = spheres.owner[s];
    const double rx = spheres.x[s] - bodies.x[b], ry = spheres.y[s] - bodies.y[b],
                 rz = spheres.z[s] - bodies.z[b];
    const double wx = bodies.owx[b], wy = bodies.owy[b], wz = bodies.owz[b];
    f(bodies.vx[b] + wy * rz - wz * ry);
    *out += ' ';
    f(bodies.vy[b] + wz * rx - wx * rz);
    *out += ' ';
    f(bodies.vz[b] + wx * ry - wy * rx);
  });
  array(3, [&](std::size_t s) {
    const std::size_t b = spheres.owner[s];
    f(std::sqrt(bodies.fx[b] * bodies.fx[b] + bodies.fy[b] * bodies.fy[b] +
                bodies.fz[b] * bodies.fz[b]));
  });
  array(4, [&](std::size_t s) {
    f(spheres.x[s]);
    *out += ' ';
    f(spheres.y[s]);
    *out += ' ';
    f(spheres.z[s]);
  });
  array(5, [&](std::size_t s) { u(s); });
  array(6, [&](std::size_t s) { u(s + 1); });
  array(7, [&](std::size_t) { *out += '1'; });
}

/// A snapshot of n spheres at time `time` [s] as pieces to write one after the other (their
/// concatenation is the file's text, as write_vtu writes it): views of `tags`, which it fills with
/// the file's own text (its header, the arrays' tags, its end; cleared first), and of `lines`, the
/// lines (vtu_lines) of P consecutive ranges of the spheres 0 .. n-1 in order, lines[vtu_arrays p +
/// k] holding array k of piece p. The views are valid while `tags` and `lines` are unchanged; the
/// lines are not copied.
inline std::vector<std::string_view> vtu_pieces(std::string& tags, double time, std::size_t n,
                                                std::span<const std::string> lines) {
  if (lines.size() % vtu_arrays != 0)
    throw std::invalid_argument("grains::io::vtu_pieces: " + std::to_string(lines.size()) +
                                " strings of lines; a piece has one per array (8)");
  tags.clear();
  // The file in order: runs of tags [begin, end) and, between them, strings of lines.
  struct Part {
    std::size_t begin = 0, end = 0;
    const std::string* lines = nullptr;
  };
  std::vector<Part> parts;
  std::size_t run = 0;  // where the run of tags being written began
  const auto u = [&](std::size_t v) {
    std::array<char, 24> buf{};
    tags.append(buf.data(), std::to_chars(buf.data(), buf.data() + buf.size(), v).ptr);
  };
  tags +=
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n"
      "  <UnstructuredGrid>\n"
      "    <FieldData>\n"
      "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
      "format=\"ascii\">";
  append_double(tags, time);
  tags +=
      "</DataArray>\n"
      "    </FieldData>\n"
      "    <Piece NumberOfPoints=\"";
  u(n);
  tags += "\" NumberOfCells=\"";
  u(n);
  tags +=
      "\">\n"
      "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
  // One DataArray: its opening tag, its lines from every piece, its end.
  const auto data_array = [&](std::size_t k, const char* open) {
    tags += "        <DataArray ";
    tags += open;
    tags += " format=\"ascii\">\n";
    parts.push_back({run, tags.size()});
    for (std::size_t p = 0; p < lines.size(); p += vtu_arrays)
      parts.push_back({0, 0, &lines[p + k]});
    run = tags.size();
    tags += "        </DataArray>\n";
  };
  data_array(0, "type=\"Float64\" Name=\"radius\"");
  data_array(1, "type=\"Int64\" Name=\"particle_id\"");
  data_array(2, "type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\"");
  data_array(3, "type=\"Float64\" Name=\"force_magnitude\"");
  tags +=
      "      </PointData>\n"
      "      <Points>\n";
  data_array(4, "type=\"Float64\" Name=\"position\" NumberOfComponents=\"3\"");
  tags +=
      "      </Points>\n"
      "      <Cells>\n";
  data_array(5, "type=\"Int64\" Name=\"connectivity\"");
  data_array(6, "type=\"Int64\" Name=\"offsets\"");
  data_array(7, "type=\"UInt8\" Name=\"types\"");
  tags +=
      "      </Cells>\n"
      "    </Piece>\n"
      "  </UnstructuredGrid>\n"
      "</VTKFile>\n";
  parts.push_back({run, tags.size()});
  std::vector<std::string_view> pieces;
  pieces.reserve(parts.size());
  for (const Part& p : parts) {
    const std::string_view v = p.lines ? std::string_view(*p.lines)
                                       : std::string_view(tags).substr(p.begin, p.end - p.begin);
    if (!v.empty()) pieces.push_back(v);
  }
  return pieces;
}

/// Writes a snapshot's pieces (vtu_pieces) to `path` one after the other, written whole and
/// renamed into place (write_atomically): a file listed in a .pvd always parses, even after a
/// full disk or a kill. Throws std::runtime_error when the file cannot be written.
inline void write_vtu_pieces(const std::filesystem::path& path,
                             std::span<const std::string_view> pieces) {
  try {
    write_atomically(path, pieces);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("grains::io::write_vtu: ") + e.what());
  }
}

/// Writes one snapshot of the spheres at time `time` [s] to `path` (.vtu). Throws
/// std::invalid_argument when a sphere's owner is not a body of `bodies`, std::runtime_error when
/// the file cannot be written.
inline void write_vtu(const std::filesystem::path& path, const SphereArrays& spheres,
                      const BodyArrays& bodies, double time) {
  check_vtu_owners(spheres, bodies);
  std::array<std::string, vtu_arrays> lines;
  vtu_lines(lines, spheres, bodies, 0, spheres.size());
  std::string tags;
  write_vtu_pieces(path, vtu_pieces(tags, time, spheres.size(), lines));
}

/// A .pvd collection indexing a time series of .vtu snapshots; rewritten whole on every add(), so
/// the file on disk is valid after each snapshot (a run that stops early leaves a usable series).
class PvdWriter {
 public:
  explicit PvdWriter(std::filesystem::path path) : path_(std::move(path)) { write(); }
  /// A collection that already lists `entries` (time [s], file): for a resumed run.
  PvdWriter(std::filesystem::path path, std::vector<std::pair<double, std::string>> entries)
      : path_(std::move(path)), entries_(std::move(entries)) {
    write();
  }

  /// Registers `file` (a path relative to the .pvd's folder, as ParaView resolves it) at `time`
  /// [s].
  void add(double time, const std::string& file) {
    entries_.emplace_back(time, file);
    write();
  }
  /// write_vtu(dir/file) and add(time, file), dir = the .pvd's folder.
  void write_snapshot(double time, const std::string& file, const SphereArrays& spheres,
                      const BodyArrays& bodies) {
    write_vtu(path_.parent_path() / file, spheres, bodies, time);
    add(time, file);
  }
  /// write_vtu_pieces(dir/file, pieces) and add(time, file): a snapshot composed in pieces
  /// (vtu_pieces).
  void write_snapshot(double time, const std::string& file,
                      std::span<const std::string_view> pieces) {
    write_vtu_pieces(path_.parent_path() / file, pieces);
    add(time, file);
  }
  std::size_t size() const noexcept { return entries_.size(); }

 private:
  // Written whole and renamed over the collection (write_atomically): a reader or a kill never
  // sees it half written.
  void write() const {
    std::ostringstream out;
    out << "<?xml version=\"1.0\"?>\n"
        << "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
        << "  <Collection>\n";
    for (const auto& [t, file] : entries_)
      out << "    <DataSet timestep=\"" << format_double(t) << "\" group=\"\" part=\"0\" file=\""
          << detail::xml_escape(file) << "\"/>\n";
    out << "  </Collection>\n"
        << "</VTKFile>\n";
    try {
      write_atomically(path_, out.str());
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(std::string("grains::io::PvdWriter: ") + e.what());
    }
  }

  std::filesystem::path path_;
  std::vector<std::pair<double, std::string>> entries_;
};

}  // namespace grains::io
