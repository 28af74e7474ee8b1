#pragma once
// Small CSV writer for grains' outputs (formats: docs/outputs.md). One header row of column names,
// then one row per record; numbers in shortest-round-trip-safe 17 significant digits (%.17g), so
// a reader recovers every double bit for bit; NaN is written "nan", infinities "inf" / "-inf".
#include <array>
#include <charconv>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <span>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace grains::io {

/// v with 17 significant digits (general format), "nan", "inf" or "-inf".
inline std::string format_double(double v) {
  std::array<char, 64> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::general, 17);
  return std::string(buf.data(), res.ptr);
}

class CsvWriter {
 public:
  /// Creates (truncates) `path` and writes the header. Column names must be non-empty and free of
  /// commas, quotes and line breaks (std::invalid_argument otherwise); std::runtime_error when the
  /// file cannot be opened.
  CsvWriter(const std::filesystem::path& path, std::vector<std::string> header) : header_(std::move(header)) {
    if (header_.empty()) throw std::invalid_argument("grains::io::CsvWriter: the header needs at least one column");
    for (const auto& name : header_)
      if (name.empty() || name.find_first_of(",\"\r\n") != std::string::npos)
        throw std::invalid_argument("grains::io::CsvWriter: column name '" + name +
                                    "' is empty or holds a comma, quote or line break");
    out_.open(path, std::ios::out | std::ios::trunc);
    if (!out_)
      throw std::runtime_error("grains::io::CsvWriter: cannot open '" + path.string() +
                               "' for writing; does its folder exist and is it writable?");
    for (std::size_t k = 0; k < header_.size(); ++k) out_ << (k ? "," : "") << header_[k];
    out_ << '\n';
    path_ = path;
  }

  /// Continues `path`, written earlier by a CsvWriter with the same header, after its first
  /// `keep_bytes` bytes (what a checkpoint recorded; rows written after it are dropped): for a
  /// run resumed from a checkpoint. Refuses a file that is shorter or has another header.
  CsvWriter(const std::filesystem::path& path, std::vector<std::string> header, std::uintmax_t keep_bytes)
      : header_(std::move(header)), path_(path) {
    std::string expected;
    for (std::size_t k = 0; k < header_.size(); ++k) expected += (k ? "," : "") + header_[k];
    std::string first;
    {
      std::ifstream in(path);
      std::getline(in, first);
    }
    std::error_code ec;
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (ec || size < keep_bytes || first != expected)
      throw std::runtime_error("grains::io::CsvWriter: cannot continue '" + path.string() + "': " +
                               (ec ? ec.message() : size < keep_bytes ? "it is shorter than when the checkpoint was written"
                                                                      : "its header is not this table's"));
    std::filesystem::resize_file(path, keep_bytes);
    out_.open(path, std::ios::out | std::ios::app);
    if (!out_) throw std::runtime_error("grains::io::CsvWriter: cannot open '" + path.string() + "' for appending");
  }

  std::size_t columns() const noexcept { return header_.size(); }
  const std::vector<std::string>& header() const noexcept { return header_; }

  /// One record; values.size() must equal the number of columns.
  void row(std::span<const double> values) {
    if (values.size() != header_.size())
      throw std::invalid_argument("grains::io::CsvWriter: a row of " + std::to_string(values.size()) +
                                  " values for " + std::to_string(header_.size()) + " columns in '" +
                                  path_.string() + "'");
    for (std::size_t k = 0; k < values.size(); ++k) out_ << (k ? "," : "") << format_double(values[k]);
    out_ << '\n';
    if (!out_) throw std::runtime_error("grains::io::CsvWriter: writing '" + path_.string() + "' failed");
  }
  void row(std::initializer_list<double> values) { row(std::span<const double>(values.begin(), values.size())); }

  /// Pushes buffered rows to the file (a time series stays readable while the run goes on).
  void flush() {
    out_.flush();
    if (!out_) throw std::runtime_error("grains::io::CsvWriter: writing '" + path_.string() + "' failed");
  }
  /// Writes what is buffered and closes the file, checking both (a full disk shows at the close as
  /// often as at a row). A table is complete only after close(); the destructor closes without a
  /// check (it may not throw).
  void close() {
    flush();
    out_.close();
    if (out_.fail()) throw std::runtime_error("grains::io::CsvWriter: closing '" + path_.string() + "' failed");
  }
  /// Bytes in the file after a flush (where a resumed run continues it).
  std::uintmax_t bytes() {
    flush();
    return static_cast<std::uintmax_t>(out_.tellp());
  }

 private:
  std::vector<std::string> header_;
  std::filesystem::path path_;
  std::ofstream out_;
};

/// Writes equal-length columns under `header` (one name per column).
inline void write_columns(const std::filesystem::path& path, std::vector<std::string> header,
                          const std::vector<std::span<const double>>& columns) {
  if (header.size() != columns.size())
    throw std::invalid_argument("grains::io::write_columns: " + std::to_string(header.size()) + " names for " +
                                std::to_string(columns.size()) + " columns");
  for (const auto& c : columns)
    if (c.size() != columns.front().size())
      throw std::invalid_argument("grains::io::write_columns: columns of unequal length for '" + path.string() + "'");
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
