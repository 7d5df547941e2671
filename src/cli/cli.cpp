// The option parser and the tool runner every program shares (rtw/cli/cli.hpp).
#include "rtw/cli/cli.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <thread>

#include "rtw/error.hpp"
#include "rtw/stream/stream.hpp"
#include "rtw/version.hpp"

namespace rtw::cli {
namespace {

std::vector<std::string> split_names(const std::string& names) {
  std::vector<std::string> out;
  std::stringstream ss(names);
  for (std::string n; std::getline(ss, n, '|');) out.push_back(n);
  return out;
}

std::string dashed(const std::string& name) {
  return (name.size() == 1 ? "-" : "--") + name;
}

// Word-wraps text to `width` columns, continuation lines indented by `indent`.
std::string wrap(const std::string& text, std::size_t indent, std::size_t width) {
  std::string out, word;
  std::size_t column = indent;
  std::istringstream words(text);
  while (words >> word) {
    if (column > indent && column + 1 + word.size() > width) {
      out += "\n" + std::string(indent, ' ');
      column = indent;
    } else if (column > indent) {
      out += ' ';
      ++column;
    }
    out += word;
    column += word.size();
  }
  return out;
}

std::string shell_quote(const std::string& arg) {
  bool plain = !arg.empty() && arg.find_first_not_of(
                                   "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                   "0123456789-_./=:,+@%") == std::string::npos;
  if (plain) return arg;
  std::string out = "'";
  for (char c : arg) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string joined(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : " ") + s;
  return out;
}

// Prints the help for --help or -h, the version for --version; false for any other argument.
bool answered(const Parser& p, const std::string& arg) {
  if (arg == "--help" || arg == "-h")
    std::cout << p.help();
  else if (arg == "--version")
    std::cout << p.program() << " (rtw) " << kVersion << "\n";
  else
    return false;
  return true;
}

}  // namespace

Default Default::value(double v) {
  return Default(Kind::value, format_number(v));
}

Default Default::value(const std::string& v) {
  return Default(Kind::value, v);
}

Default Default::value(const std::vector<std::string>& v) {
  return Default(Kind::value, joined(v));
}

std::string Default::help(const std::string& help, const std::string* shown) const {
  switch (kind_) {
    case Kind::none:
      return help;
    case Kind::words:
      return help + " (default: " + text_ + ")";
    case Kind::value:
      return text_.empty() ? help : help + " (default " + text_ + ")";
    case Kind::target:
      break;
  }
  return !shown || shown->empty() ? help : help + " (default " + *shown + ")";
}

// A command: its name and its own parser.
struct Parser::Command {
  Command(std::string n, const std::string& program, const std::string& usage)
      : name(std::move(n)), parser(program, usage) {}
  std::string name;
  Parser parser;
};

double to_double(const std::string& option, const std::string& text) {
  auto v = parse_number(text);
  if (!v || !std::isfinite(*v)) throw UsageError(option + ": '" + text + "' is not a number");
  return *v;
}

int to_int(const std::string& option, const std::string& text) {
  int v = 0;
  auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size())
    throw UsageError(option + ": '" + text + "' is not a whole number");
  return v;
}

double to_rate(const std::string& option, const std::string& text) {
  const double v = to_double(option, text);
  if (!valid_rate(v))
    throw UsageError(option +
                     " must be a rate from 1e-06 to 1e+09 (per second or per metre), not " + text);
  return v;
}

int resolve_threads(int n) {
  return n > 0 ? n : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

Parser::Parser(std::string program, std::string usage)
    : program_(std::move(program)), usage_(std::move(usage)) {}

Parser::~Parser() = default;

void Parser::option(const std::string& names, int nargs, const std::string& metavar,
                    const std::string& help, Handler handler, const Default& shown) {
  specs_.push_back(
      {split_names(names), nargs, metavar, shown.help(help, nullptr), std::move(handler)});
}

void Parser::flag(const std::string& name, bool* target, const std::string& help) {
  option(name, 0, "", help, [target](auto) { *target = true; });
}

void Parser::option(const std::string& names, std::string* target, const std::string& metavar,
                    const std::string& help, const Default& shown) {
  option(names, 1, metavar, shown.help(help, target), [target](auto v) { *target = v[0]; });
}

void Parser::option(const std::string& names, double* target, const std::string& metavar,
                    const std::string& help, const Default& shown) {
  auto n = dashed(split_names(names).back());
  const std::string text = format_number(*target);
  option(names, 1, metavar, shown.help(help, &text),
         [target, n](auto v) { *target = to_double(n, v[0]); });
}

void Parser::option(const std::string& names, int* target, const std::string& metavar,
                    const std::string& help, const Default& shown) {
  auto n = dashed(split_names(names).back());
  const std::string text = std::to_string(*target);
  option(names, 1, metavar, shown.help(help, &text),
         [target, n](auto v) { *target = to_int(n, v[0]); });
}

void Parser::option(const std::string& names, std::vector<std::string>* target,
                    const std::string& metavar, const std::string& help, const Default& shown) {
  const std::string text = joined(*target);
  option(names, 1, metavar, shown.help(help, &text), [target](auto v) { target->push_back(v[0]); });
}

void Parser::files(const std::string& names, std::vector<std::string>* target,
                   const std::string& metavar, const std::string& help) {
  option(names, kMany, metavar, help,
         [target](auto v) { target->insert(target->end(), v.begin(), v.end()); });
}

void Parser::rate(const std::string& names, double* target, const std::string& metavar,
                  const std::string& help) {
  auto n = dashed(split_names(names).back());
  option(
      names, 1, metavar, help, [target, n](auto v) { *target = to_rate(n, v[0]); },
      valid_rate(*target) ? Default::value(*target) : Default::none());
}

void Parser::threads(int* target) {
  option(
      "threads", 1, "N", "worker threads, 0 = one per core",
      [target](auto v) {
        const int n = to_int("--threads", v[0]);
        if (n < 0 || n > kMaxThreads)
          throw UsageError("--threads must be 0 (one per core) to " + std::to_string(kMaxThreads) +
                           ", not " + v[0]);
        *target = n;
      },
      Default::value(*target));
}

void Parser::subcommand(const std::string& name, const std::string& usage,
                        const std::function<void(Parser&)>& register_fn) {
  commands_.push_back(std::make_unique<Command>(name, program_, usage));
  Parser& p = commands_.back()->parser;
  p.command_ = name;
  p.parent_ = this;
  register_fn(p);
}

void Parser::input(std::string* path) {
  // "-" is standard input, which the help already says.
  option("i|input", path, "FILE", "read FILE instead of standard input", Default::none());
}

void Parser::output(std::string* path) {
  option("o|output", path, "FILE",
         "write FILE instead of standard output (written whole or not at all)", Default::none());
}

void Parser::positional(std::vector<std::string>* target, const std::string& metavar, int min,
                        int max) {
  positional_ = target;
  positional_metavar_ = metavar;
  positional_min_ = min;
  positional_max_ = max;
}

const Parser::Spec* Parser::find(const std::string& name) const {
  for (const auto& s : specs_)
    for (const auto& n : s.names)
      if (n == name) return &s;
  return nullptr;
}

std::string Parser::command_names(const std::string& separator) const {
  std::string out;
  for (const auto& c : commands_) out += (out.empty() ? "" : separator) + c->name;
  return out;
}

bool Parser::parse(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  return commands_.empty() ? parse_args(args) : parse_command(args);
}

bool Parser::parse_command(const std::vector<std::string>& args) {
  if (args.empty()) throw UsageError("missing " + command_names("|"));
  const std::string& a = args[0];
  if (answered(*this, a)) return false;
  if (a.size() > 1 && a[0] == '-') {
    const std::string option = a.substr(0, a.find('='));
    for (const auto& c : commands_)
      if (c->parser.find(option.substr(option[1] == '-' ? 2 : 1)))
        throw UsageError("give the command (" + command_names(", ") + ") before " + option);
    throw UsageError("unknown option '" + a + "'");
  }
  for (const auto& c : commands_)
    if (c->name == a) {
      command_ = a;
      return c->parser.parse_args({args.begin() + 1, args.end()});
    }
  throw UsageError("unknown command '" + a + "' (" + command_names(", ") + ")");
}

bool Parser::parse_args(const std::vector<std::string>& args) {
  // Positionals are stored as they come, so an option's handler can see how many came before it.
  std::vector<std::string> rest;
  if (positional_) positional_->clear();
  auto add_positional = [&](const std::string& a) {
    rest.push_back(a);
    if (positional_) positional_->push_back(a);
  };
  bool only_positional = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    // "-" and "-:..." (standard input named in a positional, as rtw-plot's -:CHANNEL) are not
    // options.
    if (only_positional || a == "-" || a.empty() || a[0] != '-' || a.starts_with("-:")) {
      add_positional(a);
      continue;
    }
    if (a == "--") {
      only_positional = true;
      continue;
    }
    if (answered(*this, a)) return false;
    std::string name = a.substr(a[1] == '-' ? 2 : 1);
    std::vector<std::string> values;
    if (auto eq = name.find('='); a[1] == '-' && eq != std::string::npos) {
      values.push_back(name.substr(eq + 1));
      name = name.substr(0, eq);
    }
    // A single dash takes one-letter options only ("-i"); "-5" is a positional number.
    if (a[1] != '-' && name.size() != 1) {
      if (parse_number(a)) {
        add_positional(a);
        continue;
      }
      throw UsageError("unknown option '" + a + "'");
    }
    const Spec* spec = find(name);
    if (!spec && parent_) {
      // An option of another command: say whose, not just "unknown".
      std::string owners;
      for (const auto& c : parent_->commands_)
        if (&c->parser != this && c->parser.find(name))
          owners += (owners.empty() ? "" : ", ") + c->name;
      if (!owners.empty())
        throw UsageError(command_ + ": " + a.substr(0, a.find('=')) + " is for " + owners);
    }
    if (!spec) throw UsageError("unknown option '" + a + "'");
    if (!values.empty() && spec->nargs != 1 && spec->nargs != kMany)
      throw UsageError(a + ": takes " + std::to_string(spec->nargs) + " values, not '='");
    if (spec->nargs == kMany && values.empty()) {
      auto is_value = [](const std::string& s) { return s == "-" || s.empty() || s[0] != '-'; };
      while (i + 1 < args.size() && is_value(args[i + 1])) values.push_back(args[++i]);
      if (values.empty())
        throw UsageError(dashed(name) + " needs " +
                         (spec->metavar.empty() ? std::string("a value") : spec->metavar));
    }
    while (static_cast<int>(values.size()) < spec->nargs) {
      if (++i >= args.size())
        throw UsageError(dashed(name) + " needs " +
                         (spec->metavar.empty() ? std::string("a value") : spec->metavar));
      values.push_back(args[i]);
    }
    spec->handler(values);
  }
  if (!positional_ && !rest.empty()) throw UsageError("unexpected argument '" + rest[0] + "'");
  if (positional_) {
    int n = static_cast<int>(rest.size());
    if (n < positional_min_) throw UsageError("missing " + positional_metavar_);
    if (positional_max_ >= 0 && n > positional_max_)
      throw UsageError("unexpected argument '" + rest[positional_max_] + "'");
  }
  return true;
}

std::string Parser::help() const {
  std::ostringstream out;
  out << usage_;
  if (!usage_.empty() && usage_.back() != '\n') out << "\n";
  if (!commands_.empty())
    out << "\nCommands: " << command_names(", ") << " (" << program_
        << " COMMAND --help: the options of one)\n";
  out << "\nOptions:\n";
  for (const auto& s : specs_) {
    std::string left;
    for (const auto& n : s.names) {
      if (!left.empty()) left += ", ";
      left += dashed(n);
    }
    if (!s.metavar.empty()) left += " " + s.metavar;
    out << "  " << left;
    if (left.size() < 26)
      out << std::string(26 - left.size(), ' ');
    else
      out << "\n" << std::string(28, ' ');
    out << wrap(s.help, 28, 100) << "\n";
  }
  out << "  -h, --help                show this help and exit\n"
      << "      --version             show the version and exit\n"
      << "\nExit status: 0 success, 1 bad data or runtime failure, 2 bad usage.\n"
      << "See man " << program_ << ".\n";
  return out.str();
}

Tool::Tool(std::string program, std::string usage, int argc, char** argv)
    : parser_(program, std::move(usage)), argc_(argc), argv_(argv) {
  command_line_ = program;
  for (int i = 1; i < argc; ++i) command_line_ += " " + shell_quote(argv[i]);
}

std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c != 0x7f) {
      out += ch;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  return out;
}

int Tool::run(const std::function<void()>& body) {
  const std::string& p = parser_.program();
  // One line, whatever the message echoes (file names, option values, header values).
  auto say = [&](const std::string& message) {
    std::cerr << p << ": error: " << printable(message) << "\n";
  };
  try {
    if (!parser_.parse(argc_, argv_)) {
      std::cout.flush();
      return std::cout ? 0 : 1;
    }
    body();
    return 0;
  } catch (const UsageError& e) {
    // A command's options are in its own help.
    const std::string& c = parser_.command();
    say(std::string(e.what()) + " (see " + p + (c.empty() ? "" : " " + c) + " --help)");
    return 2;
  } catch (const DataError& e) {
    say((e.source().empty() ? "" : e.source() + ": ") + e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    say("out of memory");
    return 1;
  } catch (const std::exception& e) {
    say(e.what());
    return 1;
  }
}

bool stderr_is_terminal() {
  return ::isatty(STDERR_FILENO) == 1;
}

}  // namespace rtw::cli
