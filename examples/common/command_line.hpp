#pragma once
// The command line of grains' tools, on CLI11 (Debian libcli11-dev 2.1; docs/design.md, "The
// tools' command lines"): one parser for the four tools, so that they share the conventions —
// `--flag value` and `--flag=value`, a generated --help, --version, `--config FILE` (TOML: one
// `flag = value` line per flag, the flag's long name without the dashes; what the command line
// gives wins over the file), the last of a repeated flag wins, and one line on stderr with exit
// code 2 for anything wrong — and their number rules: every number is finite, an integer is
// decimal (CLI11 alone would read 010 as octal 8 and accept nan and inf), and a bound is checked
// where the flag is read, named in the message with the value given.
//
// A configuration file is strict (parse_config): one `key = value` line per flag, keys
// [a-z0-9][a-z0-9-]* naming a flag, each given once; a value is a number or bare word, true or
// false, a "quoted string" (escapes \" and \\ only) or a [a, b, c] list on one line; `#` starts
// a comment, blank lines are allowed. Anything else — a repeated key, a [section], `==`, a line
// without `=`, an unclosed quote or list — is refused, exit 2, as `PROGRAM: --config FILE:LINE:
// what is wrong`. CLI11 2.1's own TOML reader accepts all of these silently or with a message
// that names no line (a repeated key kept its first value, `cells = [4, 4` was ignored,
// `friction == 0.9` read 0.9, `[section]` became "no flag 'section.++'"), and does not undo the
// escapes TOML strings carry. So the files are read here, twice over the same grammar: before
// CLI11 parses, every `--config FILE` of the command line is found (a first look at the
// arguments, as CLI11 will see them: up to a `--`) and checked with its name and line numbers
// (CLI11's Config interface hands its reader a stream, not the file's name); then CLI11 gets
// the entries from the same parser (StrictConfig), decoded, so that what was checked is what
// is read.
//
// This header belongs to the tools (examples/), not to the library: the library has no
// dependency on CLI11.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <grains/core/message_number.hpp>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "json.hpp"

#ifndef GRAINS_VERSION
#error "GRAINS_VERSION is set by examples/CMakeLists.txt (the project version)"
#endif

namespace grains_tools {

/// A number as a message prints it (6 significant digits).
inline std::string num(double x) { return grains::message_number(x, 6); }

/// The text as a finite double, or nothing: trailing characters, overflow, nan and inf refused,
/// and a value below the smallest double (1e-400 would read as 0); subnormals (4.9e-324) are
/// doubles and accepted.
inline std::optional<double> finite_number(const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(x) ||
      (errno == ERANGE && x == 0.0))
    return std::nullopt;
  return x;
}

/// Appended to the message of a number refused: what a double holds.
inline constexpr const char* not_a_double_hint = " (0, or a magnitude from 4.9e-324 to 1.8e308)";

/// The text as a decimal integer, or nothing.
inline std::optional<long long> decimal_integer(const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE) return std::nullopt;
  return x;
}

/// A bound on a number flag: `ok(x)` or the message "must be <what>, got x".
struct Bound {
  std::function<bool(double)> ok;
  std::string what;  ///< e.g. "> 0", "in (0, 1]"
};
inline Bound positive() {
  return {[](double x) { return x > 0.0; }, "> 0"};
}
inline Bound non_negative() {
  return {[](double x) { return x >= 0.0; }, ">= 0"};
}
inline Bound at_least(double lo) {
  return {[lo](double x) { return x >= lo; }, ">= " + num(lo)};
}
inline Bound in_range(double lo, double hi, std::string what) {
  return {[lo, hi](double x) { return x >= lo && x <= hi; }, std::move(what)};
}

/// The value of a configuration entry as TOML writes it: numbers with all 17 digits (the run is
/// repeated to the bit), strings quoted.
inline std::string toml_number(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}
/// A TOML basic string escapes `"` and `\` as a JSON string does: one quoting serves both.
inline std::string toml_string(const std::string& s) { return grains::tools::json_string(s); }

/// A configuration as `--config` reads it: a comment naming the tool, then `key = value` lines
/// (values already in TOML: `toml_number`, `toml_string`, `true`, `[1, 2, 3]`).
inline std::string config_text(const std::string& program,
                               const std::vector<std::pair<std::string, std::string>>& entries) {
  std::string out = "# " + program + " " + GRAINS_VERSION +
                    ": the configuration of a run; repeat it with `" + program +
                    " --config FILE`\n";
  for (const auto& [key, value] : entries) out += key + " = " + value + "\n";
  return out;
}

/// A configuration file that breaks the grammar of the header: what() is "FILE:LINE: what is
/// wrong (how to write it)".
class ConfigFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One line `key = value` of a configuration file.
struct ConfigEntry {
  std::string key;
  std::vector<std::string> values;  ///< decoded: the value, or a list's items
  bool list = false;                ///< written as [a, b, c]
  int line = 0;                     ///< 1 for the first line
};

/// The entries of a configuration file read from `in` (named `name` in messages), each key
/// once; ConfigFileError at the first line that breaks the grammar (the header's).
inline std::vector<ConfigEntry> parse_config(std::istream& in, const std::string& name) {
  std::vector<ConfigEntry> entries;
  int number = 0;
  auto fail = [&](const std::string& what) {
    return ConfigFileError(name + ":" + std::to_string(number) + ": " + what);
  };
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  // Characters a bare value cannot hold (they belong to strings, lists, keys and comments).
  const std::string not_bare = "\"'[]=,#";
  for (std::string line; std::getline(in, line);) {
    ++number;
    std::size_t at = 0;
    const auto skip = [&] {
      while (at < line.size() && space(line[at])) ++at;
    };
    skip();
    if (at == line.size() || line[at] == '#') continue;
    if (line[at] == '[')
      throw fail(
          "a [section] line; the tools' configuration has no sections (write `flag = value` lines "
          "only)");
    const std::size_t eq = line.find('=', at);
    if (eq == std::string::npos || line.find('#', at) < eq)
      throw fail("no '=' in '" + line.substr(at) +
                 "' (a line is `flag = value`; a flag without a value is written "
                 "`flag = true`)");
    std::size_t key_end = eq;
    while (key_end > at && space(line[key_end - 1])) --key_end;
    ConfigEntry e{line.substr(at, key_end - at), {}, false, number};
    const bool key_ok = !e.key.empty() && std::all_of(e.key.begin(), e.key.end(), [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-';
    }) && e.key.front() != '-';
    if (!key_ok)
      throw fail(
          "'" + e.key +
          "' is not a key (a key is a flag's long name without the dashes: lower-case letters, "
          "digits and '-')");
    for (const auto& seen : entries)
      if (seen.key == e.key)
        throw fail("'" + e.key + "' is given twice (first at line " + std::to_string(seen.line) +
                   "; give each flag once)");
    at = eq + 1;
    skip();
    if (at == line.size() || line[at] == '#')
      throw fail("no value after '" + e.key + " =' (give one, or drop the line)");
    if (line[at] == '=')
      throw fail("'==' after '" + e.key + "' (one '=' between a flag and its value)");
    // One value at `at`: a quoted string or a bare word; appended to e.values.
    const auto value = [&](const char* in_what) {
      if (line[at] == '"') {
        std::string text;
        for (++at;; ++at) {
          if (at == line.size())
            throw fail("unclosed quote" + std::string(in_what) +
                       " (a string ends with '\"' on its line)");
          const char c = line[at];
          if (c == '"') break;
          if (c == '\\') {
            if (at + 1 == line.size() || (line[at + 1] != '"' && line[at + 1] != '\\'))
              throw fail("an escape other than \\\" and \\\\ in a string" + std::string(in_what) +
                         " (write a backslash as \\\\)");
            ++at;
          }
          text += line[at];
        }
        ++at;  // past the closing quote
        e.values.push_back(std::move(text));
        return;
      }
      const std::size_t start = at;
      while (at < line.size() && !space(line[at]) && not_bare.find(line[at]) == std::string::npos)
        ++at;
      if (at == start)
        throw fail("'" + line.substr(start) + "' is not a value" + in_what +
                   " (a number or word, true or false, a \"quoted string\" or a [a, b, c] list on "
                   "one line)");
      e.values.push_back(line.substr(start, at - start));
    };
    if (line[at] == '[') {
      e.list = true;
      ++at;
      skip();
      if (at < line.size() && line[at] == ']') throw fail("an empty list for '" + e.key + "'");
      for (;;) {
        skip();
        if (at == line.size() || line[at] == '#')
          throw fail("the list of '" + e.key +
                     "' is not closed on its line (write [a, b, c] on one line)");
        value(" in the list");
        skip();
        if (at < line.size() && line[at] == ']') {
          ++at;
          break;
        }
        if (at == line.size() || line[at] == '#')
          throw fail("the list of '" + e.key +
                     "' is not closed on its line (write [a, b, c] on one line)");
        if (line[at] != ',')
          throw fail("'" + line.substr(at) + "' in the list of '" + e.key +
                     "' (items are separated by ',')");
        ++at;
      }
    } else {
      value("");
    }
    skip();
    if (at < line.size() && line[at] != '#')
      throw fail("'" + line.substr(at) + "' after the value of '" + e.key +
                 "' (one value per line; a list is "
                 "written [a, b, c], a string with spaces or commas between quotes)");
    entries.push_back(std::move(e));
  }
  return entries;
}

/// The entries of the configuration file `file`; ConfigFileError when it cannot be read or
/// breaks the grammar.
inline std::vector<ConfigEntry> parse_config_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in)
    throw ConfigFileError(file.string() + ": cannot be read (" + std::string(std::strerror(errno)) +
                          ")");
  return parse_config(in, file.string());
}

/// The entries of a configuration file (key -> its values), as `--config` reads them
/// (StrictConfig); ConfigFileError as parse_config_file.
inline std::vector<CLI::ConfigItem> read_config(const std::filesystem::path& file) {
  std::vector<CLI::ConfigItem> items;
  for (auto& e : parse_config_file(file)) {
    items.emplace_back();
    items.back().name = std::move(e.key);
    items.back().inputs = std::move(e.values);
  }
  return items;
}

/// CLI11's reader of `--config` files, on parse_config: the files were checked, with their names,
/// before CLI11 parses (CommandLine::parse); this reads them again for CLI11, decoded.
class StrictConfig : public CLI::ConfigTOML {
 public:
  std::vector<CLI::ConfigItem> from_config(std::istream& in) const override {
    std::vector<CLI::ConfigItem> items;
    for (auto& e : parse_config(in, "the configuration file")) {
      items.emplace_back();
      items.back().name = std::move(e.key);
      items.back().inputs = std::move(e.values);
    }
    return items;
  }
};

/// --help as the tools print it: each flag with its value's name, its description wrapped to
/// 100 columns (CLI11 2.1 prints it on one line), without CLI11's "Excludes:" notes (the
/// descriptions say which flags go together).
class HelpFormatter : public CLI::Formatter {
 public:
  std::string make_option_opts(const CLI::Option* opt) const override {
    return opt->get_type_name().empty() || opt->get_type_size() == 0 ? ""
                                                                     : " " + opt->get_type_name();
  }
  std::string make_option_desc(const CLI::Option* opt) const override {
    const std::size_t width = 100 - get_column_width();
    std::string out, line;
    std::istringstream words(opt->get_description());
    for (std::string w; words >> w;) {
      if (!line.empty() && line.size() + 1 + w.size() > width) {
        out += line + "\n";
        line.clear();
      }
      line += (line.empty() ? "" : " ") + w;
    }
    return out + line;
  }
};

/// One tool's command line.
class CommandLine {
 public:
  /// `description` opens --help, `footer` closes it (outputs, exit codes).
  CommandLine(std::string program, const std::string& description, const std::string& footer)
      : program_(std::move(program)), app_(description, program_) {
    app_.footer(footer);
    app_.set_version_flag("--version", std::string(program_) + " (grains " + GRAINS_VERSION + ")",
                          "print the version and exit");
    app_.set_config("--config", "",
                    "read flags from a TOML file (flag = value lines, as the tool writes them)")
        ->type_name("FILE");
    app_.allow_config_extras(CLI::config_extras_mode::error);
    app_.config_formatter(std::make_shared<StrictConfig>());
    app_.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
    app_.formatter(std::make_shared<HelpFormatter>());
    app_.get_formatter()->column_width(30);
  }

  CLI::App& app() { return app_; }
  const std::string& program() const { return program_; }

  /// A finite number, optionally bounded.
  CLI::Option* number(const std::string& flag, double& target, const std::string& help,
                      std::optional<Bound> bound = std::nullopt) {
    return add_number(flag, help, std::move(bound), [&target](double x) { target = x; });
  }
  CLI::Option* number(const std::string& flag, std::optional<double>& target,
                      const std::string& help, std::optional<Bound> bound = std::nullopt) {
    return add_number(flag, help, std::move(bound), [&target](double x) { target = x; });
  }

  /// A finite number, optionally bounded, handed to `store` (a flag that is converted or fills
  /// more than one member).
  CLI::Option* number(const std::string& flag, std::function<void(double)> store,
                      const std::string& help, std::optional<Bound> bound = std::nullopt) {
    return add_number(flag, help, std::move(bound), std::move(store));
  }

  /// A decimal integer in [lo, hi].
  CLI::Option* integer(const std::string& flag, long long& target, const std::string& help,
                       long long lo, long long hi) {
    auto* o = app_.add_option_function<std::string>(
        flag,
        [flag, &target, lo, hi](const std::string& v) {
          const auto x = decimal_integer(v);
          if (!x) fail(flag, "needs an integer, got '" + v + "'");
          if (*x < lo || *x > hi)
            fail(flag,
                 "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + v);
          target = *x;
        },
        help);
    return o->type_name("N");
  }

  /// `n` finite numbers, `a,b,c` on the command line (or `[a, b, c]` in a file), given to `take`.
  CLI::Option* numbers(const std::string& flag, std::size_t n,
                       std::function<void(const std::vector<double>&)> take,
                       const std::string& help, const std::string& type_name) {
    auto* o = app_.add_option_function<std::vector<std::string>>(
        flag,
        [flag, n, take = std::move(take)](const std::vector<std::string>& items) {
          std::string joined;
          for (const auto& s : items) joined += (joined.empty() ? "" : ",") + s;
          if (items.size() != n)
            fail(flag,
                 "needs " + std::to_string(n) + " comma-separated numbers, got '" + joined + "'");
          std::vector<double> v;
          for (const auto& s : items) {
            const auto x = finite_number(s);
            if (!x)
              fail(flag, "'" + s + "' is not a finite number" + std::string(not_a_double_hint));
            v.push_back(*x);
          }
          take(v);
        },
        help);
    // Each occurrence on its own (trigger_on_parse: the callback runs as the occurrence is read, so
    // the last one wins, as for every flag), its own count checked.
    o->delimiter(',')
        ->expected(1, 1 << 20)
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
        ->trigger_on_parse();
    return o->type_name(type_name);
  }

  /// A string (a path, a name). Refused when it holds '#' or a line break, which a configuration
  /// file cannot hold (CLI11 2.1 reads '#' as the start of a comment, even between quotes).
  CLI::Option* text(const std::string& flag, std::string& target, const std::string& help,
                    const std::string& type_name) {
    return add_text(flag, help, type_name, [&target](const std::string& v) { target = v; });
  }
  CLI::Option* text(const std::string& flag, std::optional<std::string>& target,
                    const std::string& help, const std::string& type_name) {
    return add_text(flag, help, type_name, [&target](const std::string& v) { target = v; });
  }

  /// A flag without a value.
  CLI::Option* flag(const std::string& flag, bool& target, const std::string& help) {
    return app_.add_flag(flag, target, help);
  }

  /// The flags given (on the command line or in the --config file), by their long names.
  std::vector<std::string> given() const {
    std::vector<std::string> names;
    for (const CLI::Option* opt : app_.get_options())
      if (opt->count() > 0) names.push_back(opt->get_name());
    return names;
  }

  /// Parses the command line. Returns the exit code when the tool stops here: 0 after --help or
  /// --version (printed on stdout), 2 after a bad command line (one line on stderr); nothing when
  /// the tool goes on.
  std::optional<int> parse(std::vector<std::string> args) {
    try {
      check_config_files(args);
    } catch (const ConfigFileError& e) {
      std::cerr << program_ << ": --config " << e.what() << " (see --help)\n";
      return 2;
    }
    std::reverse(args.begin(), args.end());  // (CLI11 takes them last first)
    try {
      app_.parse(args);
    } catch (const ConfigFileError& e) {  // a file changed since check_config_files read it
      std::cerr << program_ << ": --config: " << e.what() << " (see --help)\n";
      return 2;
    } catch (const CLI::CallForHelp&) {
      std::cout << app_.help();
      return 0;
    } catch (const CLI::CallForAllHelp&) {
      std::cout << app_.help();
      return 0;
    } catch (const CLI::CallForVersion&) {
      std::cout << app_.version() << "\n";
      return 0;
    } catch (const CLI::ParseError& e) {
      std::string what = e.what();
      if (const auto colon = what.find(": 1 required ");
          colon != std::string::npos && what.ends_with(" missing"))
        what = what.substr(0, colon) + " needs a value";  // (CLI11: "--dt: 1 required X missing")
      else if (const std::string head = "INI was not able to parse "; what.rfind(head, 0) == 0)
        what = "--config: no flag '" + what.substr(head.size()) +
               "' (a key is a flag's long name without the dashes: see --help)";
      for (auto& c : what)
        if (c == '\n') c = ' ';
      std::cerr << program_ << ": " << what << " (see --help)\n";
      return 2;
    }
    return std::nullopt;
  }
  std::optional<int> parse(int argc, const char* const* argv) {
    return parse(std::vector<std::string>(argv + 1, argv + argc));
  }

 private:
  [[noreturn]] static void fail(const std::string& flag, const std::string& message) {
    throw CLI::ValidationError(flag, message);
  }

  /// Checks every `--config FILE` (or `--config=FILE`) of `args` (before a `--`) against the
  /// grammar and the flags of this tool: ConfigFileError "FILE:LINE: ...". A file that does not
  /// exist is left to CLI11 (its message names it).
  void check_config_files(const std::vector<std::string>& args) const {
    for (std::size_t i = 0; i < args.size(); ++i) {
      if (args[i] == "--") break;
      std::string file;
      if (args[i] == "--config" && i + 1 < args.size())
        file = args[i + 1];
      else if (args[i].rfind("--config=", 0) == 0)
        file = args[i].substr(9);
      else
        continue;
      std::error_code ec;
      if (file.empty() || !std::filesystem::is_regular_file(file, ec)) continue;
      for (const ConfigEntry& e : parse_config_file(file)) {
        const std::string at = file + ":" + std::to_string(e.line) + ": ";
        const CLI::Option* opt = app_.get_option_no_throw("--" + e.key);
        if (!opt)
          throw ConfigFileError(at + "no flag '" + e.key +
                                "' (a key is a flag's long name without the dashes: see --help)");
        if (opt == app_.get_config_ptr() || opt == app_.get_help_ptr() ||
            opt == app_.get_version_ptr())
          throw ConfigFileError(
              at + "'" + e.key +
              "' is not read from a configuration file (give it on the command line)");
        if (opt->get_expected_min() == 0) {  // a flag without a value
          if (e.list || (e.values[0] != "true" && e.values[0] != "false"))
            throw ConfigFileError(at + "'" + e.key +
                                  "' is a flag without a value: give true or false");
        } else if (e.list && opt->get_expected_max() == 1) {
          throw ConfigFileError(at + "'" + e.key + "' takes one value, not a list");
        }
      }
    }
  }

  CLI::Option* add_text(const std::string& flag, const std::string& help,
                        const std::string& type_name,
                        std::function<void(const std::string&)> store) {
    auto* o = app_.add_option_function<std::string>(
        flag,
        [flag, store = std::move(store)](const std::string& v) {
          if (v.find_first_of("#\n\r") != std::string::npos)
            fail(flag, "'" + v +
                           "' holds '#' or a line break, which the run's configuration file cannot "
                           "hold; choose another name");
          store(v);
        },
        help);
    return o->type_name(type_name);
  }

  CLI::Option* add_number(const std::string& flag, const std::string& help,
                          std::optional<Bound> bound, std::function<void(double)> store) {
    auto* o = app_.add_option_function<std::string>(
        flag,
        [flag, bound = std::move(bound), store = std::move(store)](const std::string& v) {
          const auto x = finite_number(v);
          if (!x)
            fail(flag, "needs a finite number, got '" + v + "'" + std::string(not_a_double_hint));
          if (bound && !bound->ok(*x)) fail(flag, "must be " + bound->what + ", got " + num(*x));
          store(*x);
        },
        help);
    return o->type_name("X");
  }

  std::string program_;
  CLI::App app_;
};

}  // namespace grains_tools
