// The option parser: values, aliases, files after one flag, errors.
#include <gtest/gtest.h>

#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"

namespace rtw::cli {
namespace {

struct Argv {
  explicit Argv(std::vector<std::string> a) : args(std::move(a)) {
    for (auto& s : args) ptrs.push_back(s.data());
  }
  int argc() { return static_cast<int>(ptrs.size()); }
  char** argv() { return ptrs.data(); }
  std::vector<std::string> args;
  std::vector<char*> ptrs;
};

TEST(Parser, ParsesEveryKindOfOption) {
  Parser p("rtw-x", "usage");
  bool flag = false;
  double rate = 0;
  int order = 2;
  std::string in, name;
  std::vector<std::string> channels, files;
  double lo = 0, hi = 0;
  p.flag("causal", &flag, "h");
  p.option("rate", &rate, "R", "h");
  p.option("order", &order, "N", "h");
  p.option("channel", &channels, "NAME", "h");
  p.option("bandpass", 2, "LO HI", "h", [&](auto v) {
    lo = to_double("--bandpass", v[0]);
    hi = to_double("--bandpass", v[1]);
  });
  p.input(&in);
  p.option("name", &name, "N", "h");
  p.positional(&files, "FILE");
  Argv a({"rtw-x", "--causal", "--rate=2667", "--order", "4", "--channel", "a", "--channel", "b",
          "--bandpass", "1", "1000", "-i", "x.rtw", "f1", "--name", "-5", "--", "--f2"});
  ASSERT_TRUE(p.parse(a.argc(), a.argv()));
  EXPECT_TRUE(flag);
  EXPECT_EQ(rate, 2667);
  EXPECT_EQ(order, 4);
  EXPECT_EQ(channels, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(lo, 1);
  EXPECT_EQ(hi, 1000);
  EXPECT_EQ(in, "x.rtw");
  EXPECT_EQ(name, "-5");
  EXPECT_EQ(files, (std::vector<std::string>{"f1", "--f2"}));
}

TEST(Parser, BadUsageThrowsUsageError) {
  auto parse = [](std::vector<std::string> args) {
    Parser p("rtw-x", "usage");
    double rate = 0;
    p.option("rate", &rate, "R", "h");
    args.insert(args.begin(), "rtw-x");
    Argv a(args);
    p.parse(a.argc(), a.argv());
  };
  EXPECT_THROW(parse({"--nope"}), UsageError);
  EXPECT_THROW(parse({"--rate"}), UsageError);
  EXPECT_THROW(parse({"--rate", "fast"}), UsageError);
  EXPECT_THROW(parse({"--rate", "nan"}), UsageError);
  EXPECT_THROW(parse({"stray"}), UsageError);
  EXPECT_THROW(parse({"-rate", "1"}), UsageError);
  EXPECT_NO_THROW(parse({"--rate", "1e3"}));
}

TEST(Tool, MapsErrorsToExitCodesAndQuotesTheCommandLine) {
  Argv a({"rtw-x", "--title", "a b", "--q=it's"});
  Tool t("rtw-x", "usage", a.argc(), a.argv());
  std::string title, q;
  t.parser().option("title", &title, "T", "h");
  t.parser().option("q", &q, "Q", "h");
  EXPECT_EQ(t.command_line(), "rtw-x --title 'a b' '--q=it'\\''s'");
  EXPECT_EQ(t.run([] {}), 0);
  EXPECT_EQ(t.run([] { throw DataError("f.rtw", "bad"); }), 1);
  EXPECT_EQ(t.run([] { throw UsageError("bad"); }), 2);
  EXPECT_EQ(t.run([] { throw std::runtime_error("other"); }), 1);
}

// The help line of option `name` in p.help(), from the option to the end of its text.
std::string help_of(const Parser& p, const std::string& name) {
  const std::string h = p.help();
  const auto at = h.find("  " + name);
  if (at == std::string::npos) return "";
  std::string line = h.substr(at + 2, h.find("\n  -", at + 1) - at - 2);
  // Unwrap: the help is word-wrapped at 100 columns.
  std::string flat;
  for (char c : line)
    if (c != '\n' && !(c == ' ' && !flat.empty() && flat.back() == ' ')) flat += c;
  return flat;
}

TEST(Parser, HelpShowsEachDefaultFromItsTarget) {
  Parser p("rtw-x", "usage");
  double beta = 5, tol = 1e-3, rate = 0, fs = 2667;
  int order = 2, channels = 0, threads = 0;
  std::string method = "cvode", name;
  std::vector<std::string> fixed = {"m_us", "k_s"}, none;
  bool flag = false;
  p.option("beta", &beta, "B", "Kaiser beta");
  p.option("tol", &tol, "T", "tolerance");
  p.option("order", &order, "N", "order");
  p.option("method", &method, "M", "method");
  p.option("name", &name, "NAME", "name");
  p.option("fix", &fixed, "KEY", "held");
  p.option("channel", &none, "NAME", "channel");
  p.option("channels", &channels, "N", "channels", Default::none());
  p.option("padlen", &order, "N", "extension", Default::words("SciPy's"));
  p.option(
      "seed", 1, "S", "seed", [](auto) {}, Default::value(42));
  p.option("window", 1, "S", "window", [](auto) {});
  p.rate("rate", &rate, "R", "rate");
  p.rate("fs", &fs, "R", "fs");
  p.threads(&threads);
  p.flag("causal", &flag, "causal");
  EXPECT_EQ(help_of(p, "--beta"), "--beta B Kaiser beta (default 5)");
  EXPECT_EQ(help_of(p, "--tol"), "--tol T tolerance (default 0.001)");
  EXPECT_EQ(help_of(p, "--order"), "--order N order (default 2)");
  EXPECT_EQ(help_of(p, "--method"), "--method M method (default cvode)");
  EXPECT_EQ(help_of(p, "--name"), "--name NAME name");
  EXPECT_EQ(help_of(p, "--fix"), "--fix KEY held (default m_us k_s)");
  EXPECT_EQ(help_of(p, "--channel "), "--channel NAME channel");
  EXPECT_EQ(help_of(p, "--channels"), "--channels N channels");
  EXPECT_EQ(help_of(p, "--padlen"), "--padlen N extension (default: SciPy's)");
  EXPECT_EQ(help_of(p, "--seed"), "--seed S seed (default 42)");
  EXPECT_EQ(help_of(p, "--window"), "--window S window");
  EXPECT_EQ(help_of(p, "--rate"), "--rate R rate");
  EXPECT_EQ(help_of(p, "--fs"), "--fs R fs (default 2667)");
  EXPECT_EQ(help_of(p, "--threads"), "--threads N worker threads, 0 = one per core (default 0)");
  EXPECT_EQ(help_of(p, "--causal"), "--causal causal");
}

TEST(Parser, TheDefaultIsTheValueAtRegistration) {
  Parser p("rtw-x", "usage");
  double v = 1;
  p.option("v", &v, "V", "value");
  v = 2;  // a later change is not the default
  EXPECT_EQ(help_of(p, "-v"), "-v V value (default 1)");
}

TEST(Parser, SubcommandsHaveTheirOwnOptions) {
  std::string params, u = "profile", in, out;
  bool states = false;
  auto parser = [&](Parser& p) {
    p.subcommand("simulate", "Usage: rtw-x simulate\n", [&](Parser& s) {
      s.option("params", &params, "FILE", "parameters");
      s.flag("states", &states, "states");
      s.input(&in);
    });
    p.subcommand("fit", "Usage: rtw-x fit\n", [&](Parser& s) {
      s.option("params", &params, "FILE", "parameters");
      s.option("u", &u, "NAME", "profile channel");
      s.option("input", &in, "FILE", "the input");
      s.output(&out);
    });
  };
  auto parse = [&](std::vector<std::string> args) {
    Parser p("rtw-x", "usage");
    parser(p);
    args.insert(args.begin(), "rtw-x");
    Argv a(args);
    p.parse(a.argc(), a.argv());
    return p.command();
  };
  auto error = [&](std::vector<std::string> args) -> std::string {
    try {
      parse(std::move(args));
    } catch (const UsageError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(parse({"fit", "--u", "p2", "--input", "x.rtw", "--params", "p.txt"}), "fit");
  EXPECT_EQ(u, "p2");
  EXPECT_EQ(in, "x.rtw");
  EXPECT_EQ(params, "p.txt");
  EXPECT_EQ(parse({"simulate", "--states", "-i", "y.rtw"}), "simulate");
  EXPECT_TRUE(states);
  EXPECT_EQ(in, "y.rtw");
  EXPECT_EQ(error({"simulate", "--u", "x"}), "simulate: --u is for fit");
  EXPECT_EQ(error({"simulate", "--u=x"}), "simulate: --u is for fit");
  EXPECT_EQ(error({"fit", "--states"}), "fit: --states is for simulate");
  EXPECT_EQ(error({"fit", "-i", "x"}), "fit: -i is for simulate");
  EXPECT_EQ(error({"fit", "--nope"}), "unknown option '--nope'");
  EXPECT_EQ(error({"fitt"}), "unknown command 'fitt' (simulate, fit)");
  EXPECT_EQ(error({}), "missing simulate|fit");
  EXPECT_EQ(error({"--params", "p", "fit"}), "give the command (simulate, fit) before --params");
  EXPECT_EQ(error({"fit", "stray"}), "unexpected argument 'stray'");

  Parser p("rtw-x", "usage");
  parser(p);
  EXPECT_NE(p.help().find("Commands: simulate, fit"), std::string::npos);
  EXPECT_EQ(p.help().find("--states"), std::string::npos);  // each command's --help lists them
}

}  // namespace
}  // namespace rtw::cli
