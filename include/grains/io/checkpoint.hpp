#pragma once
// Checkpoint files: the whole state of a Simulation, written so that a run loaded from one goes
// on to the bit as the run that never stopped (docs/checkpoint.md has the format and the rules).
//
// One list of fields serves both ways: a policy (or the Simulation) names its fields once in
//   template <class Archive> void checkpoint(Archive& a) { a.param("friction", friction);
//   a.state("x0", x0_); }
// and the same function saves (Saver: every field appended as a named record) and loads (Loader:
// a `state` field is read back; a `param` field is read and compared with the value the scene was
// built with, and a difference is refused, naming the field and both values). Records carry their
// name and element size, so a file from another scene type, another grains version or another
// machine's layout is refused where it first differs, never read as something else.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <grains/io/safe_output.hpp>
#include <optional>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace grains {

/// A checkpoint that cannot be written, or cannot be read into this scene (with the reason).
struct CheckpointError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

namespace checkpoint {

inline constexpr char magic[8] = {'G', 'R', 'A', 'I', 'N', 'S', 'C', 'K'};
/// Raised whenever a record is added, removed, renamed or changes meaning.
inline constexpr std::uint32_t format_version = 1;
inline constexpr std::uint32_t byte_order_mark = 0x01020304u;
/// Bytes before the payload: magic, version, byte-order mark, payload size.
inline constexpr std::size_t header_bytes = 8 + 4 + 4 + 8;

/// checksum() of bytes given in pieces: update() with each in order, then value() (the same
/// value as checksum() of their concatenation, however they are cut).
class Checksum {
 public:
  Checksum& update(std::span<const char> bytes) {
    if (bytes.empty()) return *this;  // (its data() may be null, which memcpy may not read)
    size_ += bytes.size();
    std::size_t at = 0;
    if (pending_ > 0) {  // complete the word a piece before left open
      at = std::min<std::size_t>(8 - pending_, bytes.size());
      std::memcpy(word_ + pending_, bytes.data(), at);
      pending_ += at;
      if (pending_ < 8) return *this;
      mix(word_);
      pending_ = 0;
    }
    const std::size_t words = (bytes.size() - at) / 8;
    for (std::size_t k = 0; k < words; ++k) mix(bytes.data() + at + 8 * k);
    at += 8 * words;
    pending_ = bytes.size() - at;
    std::memcpy(word_, bytes.data() + at, pending_);
    return *this;
  }
  std::uint64_t value() const {
    std::uint64_t tail = 0;
    std::memcpy(&tail, word_, pending_);
    const std::uint64_t h = (h_ ^ tail) * prime;
    return (h ^ size_) * prime;
  }

 private:
  static constexpr std::uint64_t prime = 0x100000001b3ull;
  void mix(const char* p) {
    std::uint64_t w;
    std::memcpy(&w, p, 8);
    h_ = (h_ ^ w) * prime;
  }
  std::uint64_t h_ = 0xcbf29ce484222325ull, size_ = 0;
  char word_[8] = {};
  std::size_t pending_ = 0;  ///< bytes of word_ given, not yet mixed
};

/// 64-bit FNV-1a over the payload taken as little 8-byte words (the tail zero-padded), then its
/// length: every step (h ^ w) * P with P odd is a bijection of h, so any one changed word changes
/// the sum.
inline std::uint64_t checksum(std::span<const char> bytes) {
  return Checksum{}.update(bytes).value();
}

namespace detail {
template <class T>
struct is_vector : std::false_type {};
template <class T, class A>
struct is_vector<std::vector<T, A>> : std::true_type {};
template <class T>
struct is_optional : std::false_type {};
template <class T>
struct is_optional<std::optional<T>> : std::true_type {};
template <class T>
concept fixed_eigen = requires {
  T::RowsAtCompileTime;
  T::ColsAtCompileTime;
  typename T::Scalar;
}
&&(T::RowsAtCompileTime > 0) && (T::ColsAtCompileTime > 0);

/// How one element is stored: its bytes (trivially copyable) or its coefficients (fixed Eigen).
template <class T>
constexpr std::size_t element_bytes() {
  if constexpr (fixed_eigen<T>)
    return sizeof(typename T::Scalar) * T::RowsAtCompileTime * T::ColsAtCompileTime;
  else {
    static_assert(std::is_trivially_copyable_v<T>,
                  "grains::checkpoint: a field must be trivially copyable, a fixed-size Eigen "
                  "matrix, a std::optional of one, or a std::vector of one");
    return sizeof(T);
  }
}
template <class T>
const char* element_data(const T& v) {
  if constexpr (fixed_eigen<T>)
    return reinterpret_cast<const char*>(v.data());
  else
    return reinterpret_cast<const char*>(&v);
}
template <class T>
char* element_data(T& v) {
  if constexpr (fixed_eigen<T>)
    return reinterpret_cast<char*>(v.data());
  else
    return reinterpret_cast<char*>(&v);
}

template <class T>
std::string show(const T& v) {
  std::ostringstream s;
  s.precision(17);
  if constexpr (std::is_enum_v<T>)
    s << static_cast<long long>(v);
  else if constexpr (std::is_same_v<T, bool>)
    s << (v ? "true" : "false");
  else if constexpr (std::is_arithmetic_v<T>)
    s << +v;
  else if constexpr (fixed_eigen<T>) {
    s << "(";
    for (Eigen::Index k = 0; k < v.size(); ++k) s << (k ? ", " : "") << v.data()[k];
    s << ")";
  } else if constexpr (is_optional<T>::value)
    return v ? show(*v) : std::string("unset");
  else if constexpr (is_vector<T>::value) {
    if constexpr (std::is_same_v<typename T::value_type, char>) {
      // Appended, not "\"" + std::string(...): GCC 12 at -O3 saw an impossible memcpy bound in
      // that operator+ (-Wstringop-overflow, a false positive) once inlined into a test.
      std::string quoted(1, '"');
      quoted.append(v.begin(), v.end());
      return quoted + '"';
    } else
      s << v.size() << " elements";
  } else
    s << "(" << sizeof(T) << " bytes)";
  return s.str();
}
}  // namespace detail

/// Appends records to a buffer (Archive for checkpoint(a) when saving).
class Saver {
 public:
  Saver() = default;
  /// A saver whose buffer holds `bytes` before it grows (counted by a Saver::counter()).
  explicit Saver(std::size_t bytes) { buf_.reserve(bytes); }
  /// A saver that only counts the bytes its records take (payload() stays empty, bytes() says
  /// how many): the first of two passes over the fields, so that the second allocates once.
  static Saver counter() {
    Saver s;
    s.counting_ = true;
    return s;
  }
  template <class T>
  void param(std::string_view name, const T& v, const char* = nullptr) {
    put(name, v);
  }
  template <class T>
  void state(std::string_view name, const T& v) {
    put(name, v);
  }
  /// Opens the fields of one part (a policy, a pass), named by its type.
  void section(std::string_view name) { put(name, std::vector<char>{}); }

  const std::vector<char>& payload() const noexcept { return buf_; }
  /// The bytes of the records so far (a counter()'s count).
  std::size_t bytes() const noexcept { return counting_ ? counted_ : buf_.size(); }

 private:
  template <class T>
  void put(std::string_view name, const T& v) {
    using D = std::remove_cvref_t<T>;
    if constexpr (detail::is_optional<D>::value) {
      const std::uint8_t has = v.has_value();
      put(name, has);
      if (has) put(name, *v);
    } else if constexpr (detail::is_vector<D>::value) {
      using E = typename D::value_type;
      header(name, detail::element_bytes<E>(), v.size(), 1);
      if constexpr (detail::fixed_eigen<E>) {
        for (const E& e : v) raw(detail::element_data(e), detail::element_bytes<E>());
      } else if (!v.empty()) {
        raw(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(E));
      }
    } else {
      header(name, detail::element_bytes<D>(), 1, 0);
      raw(detail::element_data(v), detail::element_bytes<D>());
    }
  }
  void header(std::string_view name, std::size_t element, std::uint64_t count, std::uint8_t array) {
    const auto len = static_cast<std::uint16_t>(name.size());
    raw(reinterpret_cast<const char*>(&len), 2);
    raw(name.data(), name.size());
    raw(reinterpret_cast<const char*>(&array), 1);
    const auto el = static_cast<std::uint32_t>(element);
    raw(reinterpret_cast<const char*>(&el), 4);
    raw(reinterpret_cast<const char*>(&count), 8);
  }
  void raw(const char* p, std::size_t n) {
    if (counting_)
      counted_ += n;
    else
      buf_.insert(buf_.end(), p, p + n);
  }

  std::vector<char> buf_;
  bool counting_ = false;
  std::size_t counted_ = 0;
};

/// The saver holding the records of fields(saver), its buffer allocated once: fields is called
/// twice, first on a Saver::counter(), whose count only sizes the buffer.
template <class Fields>
Saver save_all(Fields&& fields) {
  Saver count = Saver::counter();
  fields(count);
  Saver s(count.bytes());
  fields(s);
  return s;
}

/// Reads records back in the order they were saved (Archive for checkpoint(a) when loading).
class Loader {
 public:
  Loader(std::span<const char> payload, std::string source)
      : p_(payload), source_(std::move(source)) {}

  /// Reads a value the scene was built with and refuses the file if it differs (`advice`: what
  /// to do then; default: build the scene with the parameters of the run it continues).
  template <class T>
  void param(std::string_view name, const T& current, const char* advice = nullptr) {
    using D = std::remove_cvref_t<T>;
    D saved = current;
    get(name, saved);
    if (!same(saved, current))
      fail("was written with " + std::string(name) + " = " + detail::show(saved) + " (" + context_ +
           "), but this scene has " + detail::show(current) + ": " +
           (advice ? advice : "build the scene with the parameters of the run it continues"));
  }
  /// Reads a field of the state into v.
  template <class T>
  void state(std::string_view name, T& v) {
    get(name, v);
  }
  /// The next record must open part `name` (header() refuses anything else, naming both).
  void section(std::string_view name) {
    std::vector<char> none;
    get(name, none);
    context_ = std::string(name);
  }
  bool finished() const noexcept { return at_ == p_.size(); }
  [[noreturn]] void fail(const std::string& why) const {
    throw CheckpointError("grains: checkpoint " + source_ + " " + why);
  }

 private:
  template <class T>
  static bool same(const T& a, const T& b) {
    if constexpr (detail::is_optional<T>::value)
      return a.has_value() == b.has_value() && (!a || same(*a, *b));
    else if constexpr (detail::is_vector<T>::value) {
      if (a.size() != b.size()) return false;
      for (std::size_t k = 0; k < a.size(); ++k)
        if (!same(a[k], b[k])) return false;
      return true;
    } else {
      return std::memcmp(detail::element_data(a), detail::element_data(b),
                         detail::element_bytes<T>()) == 0;
    }
  }
  bool peek_name(std::string& name) const {
    if (p_.size() - at_ < 2) return false;
    std::uint16_t len;
    std::memcpy(&len, p_.data() + at_, 2);
    if (p_.size() - at_ - 2 < len) return false;
    name.assign(p_.data() + at_ + 2, len);
    return true;
  }
  template <class T>
  void get(std::string_view name, T& v) {
    if constexpr (detail::is_optional<T>::value) {
      std::uint8_t has = 0;
      get(name, has);
      if (has) {
        typename T::value_type e{};
        get(name, e);
        v = e;
      } else {
        v.reset();
      }
    } else if constexpr (detail::is_vector<T>::value) {
      using E = typename T::value_type;
      const std::uint64_t n = header(name, detail::element_bytes<E>(), 1);
      if (n > (p_.size() - at_) / std::max<std::size_t>(1, detail::element_bytes<E>()))
        fail("is cut off in '" + std::string(name) + "' (" + std::to_string(n) +
             " elements announced)");
      v.resize(static_cast<std::size_t>(n));
      if constexpr (detail::fixed_eigen<E>) {
        for (E& e : v) raw(detail::element_data(e), detail::element_bytes<E>());
      } else if (n) {
        raw(reinterpret_cast<char*>(v.data()), v.size() * sizeof(E));
      }
    } else {
      const std::uint64_t n = header(name, detail::element_bytes<T>(), 0);
      if (n != 1)
        fail("has " + std::to_string(n) + " values in '" + std::string(name) + "', 1 expected");
      raw(detail::element_data(v), detail::element_bytes<T>());
    }
  }
  std::uint64_t header(std::string_view name, std::size_t element, std::uint8_t array) {
    std::string found;
    const std::size_t at = at_;
    if (!peek_name(found))
      fail("ends (at byte " + std::to_string(at) + " of the payload) where '" + std::string(name) +
           "' belongs: it is cut off or from another scene type");
    if (found != name)
      fail("holds '" + found + "' where '" + std::string(name) + "' belongs (at byte " +
           std::to_string(at) + " of the payload, in " + context_ +
           "): it was written by another "
           "scene type or another version of grains");
    at_ += 2 + found.size();
    std::uint8_t a = 0;
    std::uint32_t el = 0;
    std::uint64_t count = 0;
    raw(reinterpret_cast<char*>(&a), 1);
    raw(reinterpret_cast<char*>(&el), 4);
    raw(reinterpret_cast<char*>(&count), 8);
    if (a != array || el != element)
      fail("stores '" + std::string(name) + "' as " + std::to_string(el) + "-byte " +
           (a ? "arrays" : "values") + ", this build as " + std::to_string(element) + "-byte " +
           (array ? "arrays" : "values") +
           ": it was written by another version of grains or "
           "another platform");
    return count;
  }
  void raw(char* dst, std::size_t n) {
    if (p_.size() - at_ < n) fail("is cut off (it ends inside a record)");
    if (n) std::memcpy(dst, p_.data() + at_, n);
    at_ += n;
  }

  std::span<const char> p_;
  std::size_t at_ = 0;
  std::string source_;
  std::string context_ = "the scene";
};

/// The payload of a checkpoint file, checked: magic, version, byte order, size and checksum.
inline std::vector<char> read_file(const std::filesystem::path& file) {
  const std::string name = "'" + file.string() + "'";
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (!f)
    throw CheckpointError("grains: cannot open checkpoint " + name + ": " + std::strerror(errno));
  std::vector<char> all;
  char chunk[1 << 16];
  for (std::size_t got; (got = std::fread(chunk, 1, sizeof chunk, f)) > 0;)
    all.insert(all.end(), chunk, chunk + got);
  const bool bad = std::ferror(f);
  std::fclose(f);
  if (bad)
    throw CheckpointError("grains: cannot read checkpoint " + name + ": " + std::strerror(errno));
  if (all.size() < header_bytes || std::memcmp(all.data(), magic, 8) != 0)
    throw CheckpointError("grains: " + name + " is not a grains checkpoint (no GRAINSCK header)");
  std::uint32_t version, bom;
  std::uint64_t size;
  std::memcpy(&version, all.data() + 8, 4);
  std::memcpy(&bom, all.data() + 12, 4);
  std::memcpy(&size, all.data() + 16, 8);
  if (bom != byte_order_mark)
    throw CheckpointError("grains: checkpoint " + name +
                          " was written on a machine of the other byte order");
  if (version != format_version)
    throw CheckpointError("grains: checkpoint " + name + " has format version " +
                          std::to_string(version) + "; this build of grains reads version " +
                          std::to_string(format_version) +
                          " (resume it with the grains version that wrote it)");
  if (all.size() - header_bytes < 8 || size != all.size() - header_bytes - 8)
    throw CheckpointError(
        "grains: checkpoint " + name + " is cut off or padded: its header announces " +
        std::to_string(size) + " bytes of state, the file holds " +
        std::to_string(all.size() < header_bytes + 8 ? 0 : all.size() - header_bytes - 8));
  std::uint64_t sum;
  std::memcpy(&sum, all.data() + header_bytes + size, 8);
  const std::span<const char> payload(all.data() + header_bytes, size);
  if (sum != checksum(payload))
    throw CheckpointError("grains: checkpoint " + name +
                          " is corrupted (its checksum does not match its "
                          "contents); resume from an earlier copy");
  return std::vector<char>(payload.begin(), payload.end());
}

/// Writes header, payload and checksum to `file` atomically and durably (io::write_atomically:
/// to file + ".tmp", fsync, rename, fsync of the folder): a crash at any moment leaves the old
/// file or the new one. Every write and the close are checked; a failure throws.
inline void write_file(const std::filesystem::path& file, std::span<const char> payload) {
  std::array<char, header_bytes> header{};
  const std::uint64_t size = payload.size(), sum = checksum(payload);
  std::memcpy(header.data(), magic, 8);
  std::memcpy(header.data() + 8, &format_version, 4);
  std::memcpy(header.data() + 12, &byte_order_mark, 4);
  std::memcpy(header.data() + 16, &size, 8);
  // Written in three pieces: the state is not copied, however large.
  const std::string_view pieces[] = {std::string_view(header.data(), header.size()),
                                     std::string_view(payload.data(), payload.size()),
                                     std::string_view(reinterpret_cast<const char*>(&sum), 8)};
  try {
    io::write_atomically(file, std::span<const std::string_view>(pieces), true);
  } catch (const std::runtime_error& e) {
    throw CheckpointError(std::string("grains: checkpoint: ") + e.what());
  }
}

}  // namespace checkpoint
}  // namespace grains
