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
#include <sstream>
#include <stdexcept>
#include <string>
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

/// Writes one snapshot of the spheres at time `time` [s] to `path` (.vtu). Throws
/// std::invalid_argument when a sphere's owner is not a body of `bodies`, std::runtime_error when
/// the file cannot be written.
inline void write_vtu(const std::filesystem::path& path, const SphereArrays& spheres,
                      const BodyArrays& bodies, double time) {
  const std::size_t n = spheres.size();
  for (std::size_t s = 0; s < n; ++s)
    if (spheres.owner[s] >= bodies.size())
      throw std::invalid_argument("grains::io::write_vtu: sphere " + std::to_string(s) +
                                  " has owner " + std::to_string(spheres.owner[s]) +
                                  " but there are " + std::to_string(bodies.size()) + " bodies");
  // Composed in memory, then written whole and renamed into place (write_atomically): a file
  // listed in a .pvd always parses, even after a full disk or a kill.
  // Appended to one string (to_chars, no stream or temporary per number): a snapshot of a large
  // scene is tens of MB of text.
  std::string out;
  out.reserve(160 * n + 1024);
  const auto f = [&](double v) { append_double(out, v); };
  const auto u = [&](std::size_t v) {
    std::array<char, 24> buf{};
    out.append(buf.data(), std::to_chars(buf.data(), buf.data() + buf.size(), v).ptr);
  };
  out +=
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n"
      "  <UnstructuredGrid>\n"
      "    <FieldData>\n"
      "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
      "format=\"ascii\">";
  f(time);
  out +=
      "</DataArray>\n"
      "    </FieldData>\n"
      "    <Piece NumberOfPoints=\"";
  u(n);
  out += "\" NumberOfCells=\"";
  u(n);
  out +=
      "\">\n"
      "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
  // One DataArray: its opening tag, a line per sphere (line(s) appends its values), its end.
  const auto data_array = [&](const char* open, auto&& line) {
    out += "        <DataArray ";
    out += open;
    out += " format=\"ascii\">\n";
    for (std::size_t s = 0; s < n; ++s) {
      line(s);
      out += '\n';
    }
    out += "        </DataArray>\n";
  };
  data_array("type=\"Float64\" Name=\"radius\"", [&](std::size_t s) { f(spheres.radius[s]); });
  data_array("type=\"Int64\" Name=\"particle_id\"", [&](std::size_t s) { u(spheres.owner[s]); });
  data_array("type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\"", [&](std::size_t s) {
    const std::size_t b = spheres.owner[s];
    const double rx = spheres.x[s] - bodies.x[b], ry = spheres.y[s] - bodies.y[b],
                 rz = spheres.z[s] - bodies.z[b];
    const double wx = bodies.owx[b], wy = bodies.owy[b], wz = bodies.owz[b];
    f(bodies.vx[b] + wy * rz - wz * ry);
    out += ' ';
    f(bodies.vy[b] + wz * rx - wx * rz);
    out += ' ';
    f(bodies.vz[b] + wx * ry - wy * rx);
  });
  data_array("type=\"Float64\" Name=\"force_magnitude\"", [&](std::size_t s) {
    const std::size_t b = spheres.owner[s];
    f(std::sqrt(bodies.fx[b] * bodies.fx[b] + bodies.fy[b] * bodies.fy[b] +
                bodies.fz[b] * bodies.fz[b]));
  });
  out +=
      "      </PointData>\n"
      "      <Points>\n";
  data_array("type=\"Float64\" Name=\"position\" NumberOfComponents=\"3\"", [&](std::size_t s) {
    f(spheres.x[s]);
    out += ' ';
    f(spheres.y[s]);
    out += ' ';
    f(spheres.z[s]);
  });
  out +=
      "      </Points>\n"
      "      <Cells>\n";
  data_array("type=\"Int64\" Name=\"connectivity\"", [&](std::size_t s) { u(s); });
  data_array("type=\"Int64\" Name=\"offsets\"", [&](std::size_t s) { u(s + 1); });
  data_array("type=\"UInt8\" Name=\"types\"", [&](std::size_t) { out += '1'; });
  out +=
      "      </Cells>\n"
      "    </Piece>\n"
      "  </UnstructuredGrid>\n"
      "</VTKFile>\n";
  try {
    write_atomically(path, out);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("grains::io::write_vtu: ") + e.what());
  }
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
