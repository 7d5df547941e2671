// The shape every rtw program shares: a usage text, options registered on a Parser, and
// Tool::run, which parses, runs the body once, and turns errors into one line on stderr and an
// exit code (0 ok, 1 bad data or runtime failure, 2 bad usage).
#pragma once

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace rtw::cli {

// How --help shows an option's default. An option with a target shows it from *target at
// registration, appended to the help as " (default X)" (Kaldi's Register), so that a default is
// written once, in the option struct: numbers as format_number writes them, strings as they
// are, lists joined by spaces, nothing for an empty string or list. Never type "(default ..." in
// a help text; where the target's value is not the default to show, say so with one of:
//   Default::none()          nothing (a sentinel such as 0 for "not given", -1 for "automatic");
//   Default::words("text")   " (default: text)", a default that is not a literal value
//                            ("the channel the model was trained on");
//   Default::value(v)        " (default v)" for an option without a target (a handler).
class Default {
 public:
  Default() = default;  // from the target
  static Default none() { return Default(Kind::none, ""); }
  static Default words(std::string text) { return Default(Kind::words, std::move(text)); }
  static Default value(double v);
  static Default value(const std::string& v);
  static Default value(const std::vector<std::string>& v);
  // The help text with the default appended; `shown` is the target's value as text (nullptr:
  // no target).
  std::string help(const std::string& help, const std::string* shown) const;

 private:
  enum class Kind { target, none, words, value };
  Default(Kind kind, std::string text) : kind_(kind), text_(std::move(text)) {}
  Kind kind_ = Kind::target;
  std::string text_;
};

class Parser {
 public:
  using Handler = std::function<void(std::span<const std::string>)>;
  static constexpr int kMany = -1;

  Parser(std::string program, std::string usage);
  ~Parser();
  Parser(const Parser&) = delete;
  Parser& operator=(const Parser&) = delete;

  // --name (no value).
  void flag(const std::string& name, bool* target, const std::string& help);
  // --name VALUE; `names` may list aliases separated by '|', e.g. "i|input". The help gets the
  // default from *target (see Default).
  void option(const std::string& names, std::string* target, const std::string& metavar,
              const std::string& help, const Default& shown = {});
  void option(const std::string& names, double* target, const std::string& metavar,
              const std::string& help, const Default& shown = {});
  void option(const std::string& names, int* target, const std::string& metavar,
              const std::string& help, const Default& shown = {});
  // Repeatable --name VALUE, collected in order.
  void option(const std::string& names, std::vector<std::string>* target,
              const std::string& metavar, const std::string& help, const Default& shown = {});
  // Files: --name F1 [F2 ...] (every argument up to the next option, so globs work) as well as
  // the repeated form --name F1 --name F2, collected in order.
  void files(const std::string& names, std::vector<std::string>* target, const std::string& metavar,
             const std::string& help);
  // --name R, a sample rate (per second or per metre): kMinRate..kMaxRate, checked when given
  // (0, negative or out of range: UsageError saying so; *target keeps its default otherwise).
  // A default is shown when *target is a valid rate (0 means "not given").
  void rate(const std::string& names, double* target, const std::string& metavar,
            const std::string& help);
  // --threads N, the same in every program: N worker threads, 0 one per core; 0..256.
  void threads(int* target);
  // --name V1 ... Vn with a handler (n may be 0; kMany: one or more, up to the next option).
  // There is no target, so no default is shown unless `shown` gives one.
  void option(const std::string& names, int nargs, const std::string& metavar,
              const std::string& help, Handler handler, const Default& shown = Default::none());
  // A command of a program of commands (rtw-qcar fit, rtw-wiener apply): the first argument
  // names it, `register_fn` registers its options on a parser of its own (at once, so that
  // defaults are read now), and `PROGRAM NAME --help` prints `usage` and those options. An
  // option of another command only is a usage error naming both ("fit: --states is for
  // simulate"). A parser with commands takes no options or positionals of its own.
  void subcommand(const std::string& name, const std::string& usage,
                  const std::function<void(Parser&)>& register_fn);
  // The command given (after parse; empty without commands). A command's own parser holds its
  // name.
  const std::string& command() const { return command_; }
  // -i FILE / -o FILE, the input and output every stream program has.
  void input(std::string* path);
  void output(std::string* path);
  // Positional arguments, [min, max] of them (max -1: any number).
  void positional(std::vector<std::string>* target, const std::string& metavar, int min = 0,
                  int max = -1);

  // Parses argv. Returns false when --help or --version was answered (the program exits 0).
  // Throws UsageError.
  bool parse(int argc, char** argv);
  std::string help() const;
  const std::string& program() const { return program_; }

 private:
  struct Spec {
    std::vector<std::string> names;
    int nargs;
    std::string metavar, help;
    Handler handler;
  };
  struct Command;
  const Spec* find(const std::string& name) const;
  bool parse_args(const std::vector<std::string>& args);
  bool parse_command(const std::vector<std::string>& args);
  std::string command_names(const std::string& separator) const;
  std::string program_, usage_;
  std::vector<Spec> specs_;
  std::vector<std::unique_ptr<Command>> commands_;
  std::string command_;
  const Parser* parent_ = nullptr;  // the program's parser, for a command's parser
  std::vector<std::string>* positional_ = nullptr;
  std::string positional_metavar_;
  int positional_min_ = 0, positional_max_ = -1;
};

// Most worker threads a program accepts.
inline constexpr int kMaxThreads = 256;
// The number of threads to run for --threads N (0: one per core).
int resolve_threads(int n);

// Strict conversions for option values; throw UsageError naming the option.
double to_double(const std::string& option, const std::string& text);
int to_int(const std::string& option, const std::string& text);
// A sample rate (see Parser::rate).
double to_rate(const std::string& option, const std::string& text);

class Tool {
 public:
  Tool(std::string program, std::string usage, int argc, char** argv);
  Parser& parser() { return parser_; }
  // The command line as one shell-quoted line, for the `history` header key.
  const std::string& command_line() const { return command_line_; }
  // Parses the options and runs body; returns the exit code.
  int run(const std::function<void()>& body);

 private:
  Parser parser_;
  int argc_;
  char** argv_;
  std::string command_line_;
};

// `text` with every control character (and DEL) written as an escape (\n, \t, \r, \xHH), so
// that a message echoing a file name, an option or a header value stays one harmless line.
std::string printable(std::string_view text);

// Whether stderr is a terminal (progress is shown only then).
bool stderr_is_terminal();

}  // namespace rtw::cli
