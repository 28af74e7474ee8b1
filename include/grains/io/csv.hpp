#pragma once
// Small CSV writer for grains' outputs (formats: docs/outputs.md). One header row of column names,
// then one row per record; numbers in shortest-round-trip-safe 17 significant digits (%.17g), so
// a reader recovers every double bit for bit; NaN is written "nan", infinities "inf" / "-inf".
// A table is written whole and atomically at its close; a time series is streamed (CsvWriter).
#include <array>
#include <cerrno>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <grains/io/safe_output.hpp>
#include <initializer_list>
#include <span>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#if defined(__unix__) || defined(__APPLE__)
#include <unistd.h>
#endif

namespace grains::io {

/// Appends v with 17 significant digits (general format), "nan", "inf" or "-inf" to `out`.
inline void append_double(std::string& out, double v) {
  std::array<char, 64> buf{};
  const auto res =
      std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::general, 17);
  out.append(buf.data(), res.ptr);
}
/// v as append_double writes it.
inline std::string format_double(double v) {
  std::string out;
  append_double(out, v);
  return out;
}

/// A CSV table or time series. Two ways to write it:
/// - a table (the two-argument constructor: final.csv, final_spheres.csv, rdf.csv, histograms):
///   its text is composed in memory and written whole by close() through write_atomically, so that
///   a kill, a full disk or an exception while it is made leaves the old file (or none), never a
///   cut-off table; a device or FIFO given as its name is written in place (safe_output.hpp).
/// - streamed (`CsvWriter::streamed`, and the resume constructor: series.csv): created now, each
///   row appended to the file, flush() pushing the rows out so that the file is readable while the
///   run goes on.
/// Every write error names the file and the system's reason (strerror).
class CsvWriter {
 public:
  /// Tag of the streamed constructor.
  struct Streamed {};
  static constexpr Streamed streamed{};

  /// A table for `path`, written by close(). Column names must be non-empty and free of commas,
  /// quotes and line breaks (std::invalid_argument otherwise). std::runtime_error now when `path`
  /// cannot be written (its folder is missing or not writable, it is a folder), so that a run
  /// fails before its work rather than at its end.
  CsvWriter(const std::filesystem::path& path, std::vector<std::string> header)
      : header_(check_header(std::move(header))), path_(path) {
    const OutputTarget target = output_target(path);
    const std::filesystem::path where =
        target.in_place ? target.path
                        : (target.path.has_parent_path() ? target.path.parent_path()
                                                         : std::filesystem::path("."));
#if defined(__unix__) || defined(__APPLE__)
    if (::access(where.c_str(), W_OK) != 0)
      throw std::runtime_error("grains::io::CsvWriter: cannot open '" + path.string() +
                               "' for writing (" + where.string() + ": " + error_text(errno) +
                               "); does its folder exist and is it writable?");
#else
    if (!target.in_place && !std::filesystem::is_directory(where))
      throw std::runtime_error("grains::io::CsvWriter: cannot open '" + path.string() +
                               "' for writing; does its folder exist and is it writable?");
#endif
    text_ = header_line() + '\n';
    uncaught_ = std::uncaught_exceptions();
  }

  /// A streamed table: creates (truncates) `path` and writes the header; std::runtime_error when
  /// the file cannot be opened.
  CsvWriter(const std::filesystem::path& path, std::vector<std::string> header, Streamed)
      : header_(check_header(std::move(header))), path_(path) {
    open_stream("wb", "open");
    text_ = header_line() + '\n';
    flush();
  }

  /// Continues `path`, written earlier by a streamed CsvWriter with the same header, after its
  /// first `keep_bytes` bytes (what a checkpoint recorded; rows written after it are dropped): for
  /// a run resumed from a checkpoint. Streamed. Refuses a file that is shorter or has another
  /// header.
  CsvWriter(const std::filesystem::path& path, std::vector<std::string> header,
            std::uintmax_t keep_bytes)
      : header_(std::move(header)), path_(path) {
    const std::string expected = header_line();
    std::string first;
    {
      std::ifstream in(path);
      std::getline(in, first);
    }
    std::error_code ec;
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (ec || size < keep_bytes || first != expected)
      throw std::runtime_error("grains::io::CsvWriter: cannot continue '" + path.string() + "': " +
                               (ec ? ec.message()
                                : size < keep_bytes
                                    ? "it is shorter than when the checkpoint was written"
                                    : "its header is not this table's"));
    std::filesystem::resize_file(path, keep_bytes, ec);
    if (ec)
      throw std::runtime_error("grains::io::CsvWriter: cannot continue '" + path.string() +
                               "': " + ec.message());
    open_stream("ab", "open for appending");
  }

  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  /// A table not closed is written here as close() would, unless an exception that began after
  /// its construction is unwinding (the table is then cut short: not written); a failure is not
  /// reported (a destructor may not throw). A stream is closed.
  ~CsvWriter() {
    if (file_) {
      if (!text_.empty()) std::fwrite(text_.data(), 1, text_.size(), file_);
      std::fclose(file_);
    } else if (!closed_ && std::uncaught_exceptions() <= uncaught_) {
      try {
        write_atomically(path_, text_);
      } catch (...) {
      }
    }
  }

  std::size_t columns() const noexcept { return header_.size(); }
  const std::vector<std::string>& header() const noexcept { return header_; }

  /// One record; values.size() must equal the number of columns.
  void row(std::span<const double> values) {
    if (values.size() != header_.size())
      throw std::invalid_argument(
          "grains::io::CsvWriter: a row of " + std::to_string(values.size()) + " values for " +
          std::to_string(header_.size()) + " columns in '" + path_.string() + "'");
    if (closed_)
      throw std::logic_error("grains::io::CsvWriter: a row after close() of '" + path_.string() +
                             "'");
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (k) text_ += ',';
      append_double(text_, values[k]);
    }
    text_ += '\n';
    // A stream writes through stdio's buffer as rows come (the bytes so far are the file's).
    if (file_ && text_.size() >= 1 << 16) flush();
  }
  void row(std::initializer_list<double> values) {
    row(std::span<const double>(values.begin(), values.size()));
  }

  /// A stream: pushes the rows to the file (a time series stays readable while the run goes on).
  /// A table: nothing (it is written whole by close()).
  void flush() {
    if (!file_) return;
    errno = 0;
    if ((!text_.empty() && std::fwrite(text_.data(), 1, text_.size(), file_) != text_.size()) ||
        std::fflush(file_) != 0)
      fail_stream("writing", errno);
    text_.clear();
  }

  /// Writes the table (write_atomically) or the stream's last rows and closes it, checking every
  /// write and the close (a full disk shows at the close as often as at a row). A table is complete
  /// only after close().
  void close() {
    if (closed_) return;
    if (file_) {
      flush();
      std::FILE* f = std::exchange(file_, nullptr);
      closed_ = true;
      errno = 0;
      if (std::fclose(f) != 0) fail_stream("closing", errno);
      return;
    }
    closed_ = true;
    try {
      write_atomically(path_, text_);
    } catch (const std::exception& e) {
      throw std::runtime_error("grains::io::CsvWriter: closing '" + path_.string() +
                               "' failed: " + e.what());
    }
    text_.clear();
  }

  /// A stream: bytes in the file after a flush (where a resumed run continues it). A table: the
  /// bytes close() will write.
  std::uintmax_t bytes() {
    if (!file_) return text_.size();
    flush();
    errno = 0;
    const long at = std::ftell(file_);
    if (at < 0) fail_stream("finding the end of", errno);
    return static_cast<std::uintmax_t>(at);
  }

 private:
  static std::vector<std::string> check_header(std::vector<std::string> header) {
    if (header.empty())
      throw std::invalid_argument("grains::io::CsvWriter: the header needs at least one column");
    for (const auto& name : header)
      if (name.empty() || name.find_first_of(",\"\r\n") != std::string::npos)
        throw std::invalid_argument("grains::io::CsvWriter: column name '" + name +
                                    "' is empty or holds a comma, quote or line break");
    return header;
  }
  std::string header_line() const {
    std::string line;
    for (std::size_t k = 0; k < header_.size(); ++k) line += (k ? "," : "") + header_[k];
    return line;
  }
  void open_stream(const char* mode, const char* what) {
    errno = 0;
    file_ = std::fopen(path_.c_str(), mode);
    if (!file_)
      throw std::runtime_error("grains::io::CsvWriter: cannot " + std::string(what) + " '" +
                               path_.string() + "' (" + error_text(errno) +
                               "); does its folder exist and is it writable?");
  }
  [[noreturn]] void fail_stream(const char* what, int e) {
    throw std::runtime_error("grains::io::CsvWriter: " + std::string(what) + " '" + path_.string() +
                             "' failed (" + error_text(e) + ")");
  }

  std::vector<std::string> header_;
  std::filesystem::path path_;
  std::string text_;           ///< a table's text; a stream's rows not yet written
  std::FILE* file_ = nullptr;  ///< a stream's file; null for a table
  bool closed_ = false;
  int uncaught_ = 0;  ///< std::uncaught_exceptions() when a table was made
};

/// Writes equal-length columns under `header` (one name per column).
inline void write_columns(const std::filesystem::path& path, std::vector<std::string> header,
                          const std::vector<std::span<const double>>& columns) {
  if (header.size() != columns.size())
    throw std::invalid_argument("grains::io::write_columns: " + std::to_string(header.size()) +
                                " names for " + std::to_string(columns.size()) + " columns");
  for (const auto& c : columns)
    if (c.size() != columns.front().size())
      throw std::invalid_argument("grains::io::write_columns: columns of unequal length for '" +
                                  path.string() + "'");
  CsvWriter w(path, std::move(header));
  std::vector<double> buf(columns.size());
  const std::size_t rows = columns.empty() ? 0 : columns.front().size();
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t k = 0; k < columns.size(); ++k) buf[k] = columns[k][r];
    w.row(buf);
  }
  w.close();
}

}  // namespace grains::io
