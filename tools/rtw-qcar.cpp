// rtw-qcar: the quarter-car model (paper section 2.1): simulate, invert, fit, params.
#include <iostream>

#include "rtw/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/qcar.hpp"
#include "rtw/stream.hpp"

namespace {

namespace q = rtw::qcar;

const char* kUsage =
    "Usage: rtw-qcar params --example\n"
    "       rtw-qcar simulate --params P [--channel NAME] [--method cvode|exact] [--states]\n"
    "       rtw-qcar invert --params P [--channel NAME] [--method cvode|exact] [--regularize]\n"
    "       rtw-qcar fit --input u.rtw --output a.rtw [--params P] [--fix KEY]... [--free-scale]\n"
    "       rtw-qcar fit -i both.rtw --u NAME --a NAME [--params P]\n"
    "The quarter-car model of the vehicle-track interaction. simulate: profile (m) in,\n"
    "axle-box acceleration (m/s^2) out. invert: acceleration in, profile out. fit: parameters\n"
    "from paired profile and acceleration (in fit, --input is the profile and --output the\n"
    "measured acceleration: the model's input and output); the fitted params on stdout.\n";

struct Options {
  std::vector<std::string> command;
  std::string input = "-", output = "-", params, channel, method = "cvode", multistep = "bdf",
              solver = "dense", u, a;
  bool example = false, states = false, allow_negative = false, regularize = false,
       free_scale = false, quiet = false;
  double rtol = q::IntegratorOptions{}.rtol, atol = q::IntegratorOptions{}.atol;
  double highpass = q::InvertOptions{}.highpass, lambda = q::InvertOptions{}.lambda;
  double zero_tol = q::kZeroTolerance;
  int global_evals = q::FitOptions{}.global_evals, max_iterations = q::FitOptions{}.max_iterations;
  int global_samples = static_cast<int>(q::FitOptions{}.global_samples);
  std::vector<std::string> fix, bounds;

  void register_on(rtw::cli::Parser& p) {
    p.positional(&command, "params|simulate|invert|fit", 1, 1);
    p.option("params", &params, "FILE", "parameters, `key: value` lines (see rtw-qcar(1))");
    p.flag("example", &example, "params: print a documented starting set");
    p.option("channel", &channel, "NAME",
             "channel to read (default: profile resp. aba, or the only channel)");
    p.option("method", &method, "cvode|exact",
             "CVODE (default) or the exact discretisation (LTI only)");
    p.option("multistep", &multistep, "bdf|adams", "CVODE method (default bdf)");
    p.option("linear-solver", &solver, "dense|band", "CVODE linear solver (default dense)");
    p.option("rtol", &rtol, "R", "CVODE relative tolerance (default 1e-10)");
    p.option("atol", &atol, "A", "CVODE absolute tolerance on every state, m and m/s (1e-14)");
    p.flag("states", &states, "simulate: also output x_s x_us v_s v_us f_contact");
    p.flag("allow-negative", &allow_negative,
           "accept negative LTI parameters (nonphysical; to study unstable inverses)");
    p.option("highpass", &highpass, "HZ", "invert: drift suppression cut-off (default 1; 0 off)");
    p.option("zero-tol", &zero_tol, "T",
             "invert: |eigenvalue| <= T ||A*|| counts as zero (default 1e-5)");
    p.flag("regularize", &regularize,
           "invert: Tikhonov-regularised deconvolution instead (for unstable inverses)");
    p.option("lambda", &lambda, "L", "invert --regularize: weight (default 1e-6)");
    p.option("u", &u, "NAME", "fit: profile channel (default profile)");
    p.option("a", &a, "NAME", "fit: acceleration channel (default aba)");
    p.option("fix", &fix, "KEY", "fit: hold KEY at its --params value (default m_us)");
    p.flag("free-scale", &free_scale, "fit: fix nothing, report the four identifiable ratios");
    p.option("bounds", &bounds, "KEY=LO:HI", "fit: search range of KEY (repeatable)");
    p.option("global-evals", &global_evals, "N", "fit: evaluations of the global search (3000)");
    p.option("global-samples", &global_samples, "N", "fit: samples the global search uses (20000)");
    p.option("max-iterations", &max_iterations, "N", "fit: Levenberg-Marquardt iterations (200)");
    p.flag("quiet", &quiet, "fit: no progress and no report on stderr");
    p.input(&input);
    p.output(&output);
  }

  q::IntegratorOptions integrator() const {
    q::IntegratorOptions o;
    if (method == "exact")
      o.method = q::Method::exact;
    else if (method != "cvode")
      throw rtw::UsageError("--method must be cvode or exact");
    if (multistep == "adams")
      o.multistep = q::Multistep::adams;
    else if (multistep != "bdf")
      throw rtw::UsageError("--multistep must be bdf or adams");
    if (solver == "band")
      o.solver = q::LinearSolver::band;
    else if (solver != "dense")
      throw rtw::UsageError("--linear-solver must be dense or band");
    if (!(rtol > 0 && rtol < 1)) throw rtw::UsageError("--rtol must be in (0, 1)");
    if (!(atol > 0)) throw rtw::UsageError("--atol must be positive");
    return o.rtol = rtol, o.atol = atol, o;
  }
};

// The time-domain channel a program computes on, checked for domain and unit.
Eigen::VectorXd channel_of(const rtw::Signal& s, const std::string& source,
                           const std::string& wanted, const std::string& fallback,
                           const std::string& unit, int* index = nullptr) {
  const rtw::Header& h = s.header;
  if (h.domain() != rtw::Domain::time)
    throw rtw::DataError(source,
                         "space-domain input: the quarter car needs a time-domain stream "
                         "(resample it to time with the vehicle speed first)");
  int c = 0;
  try {
    if (!wanted.empty())
      c = h.channel_index(wanted);
    else {
      auto names = h.names();
      auto it = std::find(names.begin(), names.end(), fallback);
      if (it != names.end())
        c = static_cast<int>(it - names.begin());
      else if (h.channels() != 1)
        throw rtw::DataError(source, std::to_string(h.channels()) + " channels and none named '" +
                                         fallback + "': choose one with --channel");
    }
  } catch (rtw::DataError& e) {
    e.set_source(source);
    throw;
  }
  const std::string got = h.units()[c];
  if (got != unit && got != "-")
    throw rtw::DataError(source,
                         "channel '" + h.names()[c] + "' has unit '" + got + "', expected " + unit);
  if (index) *index = c;
  return s.frames.col(c);
}

rtw::Signal read(const std::string& path) {
  rtw::Input in(path);
  rtw::StreamReader r(in);
  rtw::Signal s{r.header(), r.read_all()};
  return s;
}

void write(const Options& o, rtw::Header h, const std::vector<std::string>& names,
           const std::vector<std::string>& units, const rtw::Frames& frames,
           const std::string& history) {
  h.set_channels(names, units);
  h.add_history(history);
  rtw::Output out(o.output);
  rtw::StreamWriter w(out, h);
  w.write(frames);
  out.commit();
}

void simulate(const Options& o, const std::string& history) {
  const q::IntegratorOptions io = o.integrator();
  const q::QuarterCarParams p = q::read_params(o.params, o.allow_negative);
  if (io.method == q::Method::exact && !p.linear())
    throw rtw::UsageError("--method exact needs the LTI model (c_h, f_c, k_3 zero in " + o.params +
                          ")");
  rtw::Signal s = read(o.input);
  const std::string source = o.input == "-" ? "stdin" : o.input;
  Eigen::VectorXd u = channel_of(s, source, o.channel, "profile", "m");
  q::Simulation sim;
  try {
    sim = q::simulate(p, u, s.header.rate(), io, o.states);
  } catch (rtw::DataError& e) {
    if (e.source().empty()) e.set_source(source);
    throw;
  }
  std::vector<std::string> names = {"aba"}, units = {"m/s^2"};
  rtw::Frames f(u.size(), o.states ? 6 : 1);
  f.col(0) = sim.aba;
  if (o.states) {
    names.insert(names.end(), {"x_s", "x_us", "v_s", "v_us", "f_contact"});
    units.insert(units.end(), {"m", "m", "m/s", "m/s", "N"});
    f.rightCols(5) = sim.states;
  }
  write(o, s.header, names, units, f, history);
}

void invert(const Options& o, const std::string& history) {
  q::InvertOptions io;
  io.integrator = o.integrator();
  if (!(o.highpass >= 0)) throw rtw::UsageError("--highpass must be >= 0");
  if (!(o.lambda > 0)) throw rtw::UsageError("--lambda must be positive");
  if (!(o.zero_tol > 0)) throw rtw::UsageError("--zero-tol must be positive");
  io.highpass = o.highpass, io.lambda = o.lambda, io.zero_tol = o.zero_tol;
  io.regularize = o.regularize;
  const q::QuarterCarParams p = q::read_params(o.params, o.allow_negative);
  if (!p.linear() && (o.regularize || io.integrator.method == q::Method::exact))
    throw rtw::UsageError(
        "--regularize and --method exact need the LTI model (c_h, f_c, k_3 zero "
        "in " +
        o.params + ")");
  rtw::Signal s = read(o.input);
  const std::string source = o.input == "-" ? "stdin" : o.input;
  const double rate = s.header.rate();
  if (o.highpass >= rate / 2) throw rtw::UsageError("--highpass must be below rate / 2");
  Eigen::VectorXd y = channel_of(s, source, o.channel, "aba", "m/s^2");
  Eigen::VectorXd u;
  try {
    u = q::invert(p, y, rate, io);
  } catch (rtw::DataError& e) {
    if (e.source().empty()) e.set_source(o.params);
    throw;
  }
  rtw::Frames f(u.size(), 1);
  f.col(0) = u;
  write(o, s.header, {"profile"}, {"m"}, f, history);
}

void fit(const Options& o) {
  if (o.free_scale && !o.fix.empty()) throw rtw::UsageError("give --free-scale or --fix, not both");
  q::FitOptions fo;
  if (!o.fix.empty()) fo.fixed = o.fix;
  fo.free_scale = o.free_scale;
  if (o.global_evals < 0) throw rtw::UsageError("--global-evals must be >= 0");
  if (o.global_samples < 16) throw rtw::UsageError("--global-samples must be >= 16");
  if (o.max_iterations < 1) throw rtw::UsageError("--max-iterations must be >= 1");
  fo.global_evals = o.global_evals, fo.global_samples = o.global_samples;
  fo.max_iterations = o.max_iterations;
  for (const auto& b : o.bounds) {
    auto eq = b.find('='), colon = b.find(':');
    if (eq == std::string::npos || colon == std::string::npos || colon < eq)
      throw rtw::UsageError("--bounds: expected KEY=LO:HI, not '" + b + "'");
    fo.bounds.push_back({b.substr(0, eq),
                         {rtw::cli::to_double("--bounds", b.substr(eq + 1, colon - eq - 1)),
                          rtw::cli::to_double("--bounds", b.substr(colon + 1))}});
  }
  q::QuarterCarParams start = o.params.empty() ? q::example() : q::read_params(o.params);
  for (const auto& k : fo.fixed) q::param(start, k);  // UsageError on an unknown key
  // Two streams (--input profile, --output acceleration) or one holding both channels.
  const bool two = o.output != "-";
  rtw::Signal su = read(o.input);
  const std::string src_u = o.input == "-" ? "stdin" : o.input;
  rtw::Signal sa = two ? read(o.output) : su;
  const std::string src_a = two ? o.output : src_u;
  if (!two && su.header.channels() < 2)
    throw rtw::DataError(src_u,
                         "one channel only: give the measured acceleration with --output "
                         "FILE, or one stream holding both (--u NAME --a NAME)");
  Eigen::VectorXd u = channel_of(su, src_u, o.u, "profile", "m");
  Eigen::VectorXd a = channel_of(sa, src_a, o.a, "aba", "m/s^2");
  if (su.header.rate() != sa.header.rate())
    throw rtw::DataError(src_a, "rate " + rtw::format_number(sa.header.rate()) + " differs from " +
                                    rtw::format_number(su.header.rate()) + " of " + src_u);
  if (u.size() != a.size())
    throw rtw::DataError(src_a, std::to_string(a.size()) + " samples, but " + src_u + " has " +
                                    std::to_string(u.size()));
  const bool talk = !o.quiet;
  if (talk && rtw::cli::stderr_is_terminal())
    fo.progress = [](const std::string& s) {
      std::cerr << "rtw-qcar: " << s << "\r" << std::flush;
    };
  q::FitResult r;
  try {
    r = q::fit(u, a, su.header.rate(), start, fo);
  } catch (rtw::DataError& e) {
    if (e.source().empty()) e.set_source(src_a);
    throw;
  }
  if (fo.progress) std::cerr << "\n";
  if (talk) {
    std::string held;
    for (const auto& k : fo.free_scale ? std::vector<std::string>{} : fo.fixed)
      held += " " + k + " = " + rtw::format_number(q::param(start, k));
    std::cerr << "rtw-qcar: fit: only four ratios are identifiable from profile and acceleration; "
              << (fo.free_scale ? "--free-scale: the parameters below are one of the equivalent "
                                  "sets (m_us held at its start value), the ratios are the result"
                                : "held:" + held)
              << "\n";
    std::cerr << "rtw-qcar: " << r.report();
  }
  rtw::Output out("-");
  std::string text = "# rtw-qcar fit: RMSE " + rtw::format_number(r.rmse) + " m/s^2";
  text += fo.free_scale ? "; --free-scale: only the ratios are determined\n" : "\n";
  if (fo.free_scale)
    for (const auto& [k, v] : r.ratios) text += "# " + k + ": " + rtw::format_number(v) + "\n";
  out.write(text + q::format_params(r.params));
  out.commit();
}

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-qcar", kUsage, argc, argv);
  Options o;
  o.register_on(tool.parser());
  return tool.run([&] {
    const std::string& c = o.command[0];
    if (c != "fit" && (!o.fix.empty() || o.free_scale || !o.bounds.empty()))
      throw rtw::UsageError("--fix, --free-scale and --bounds are for fit");
    if (c != "simulate" && o.states) throw rtw::UsageError("--states is for simulate");
    if (c != "invert" && o.regularize) throw rtw::UsageError("--regularize is for invert");
    if (c == "params") {
      if (!o.example) throw rtw::UsageError("params: give --example");
      rtw::Output out(o.output);
      out.write(q::example_params());
      out.commit();
      return;
    }
    if (c != "simulate" && c != "invert" && c != "fit")
      throw rtw::UsageError("unknown command '" + c + "' (params, simulate, invert, fit)");
    if (c != "fit" && o.params.empty()) throw rtw::UsageError(c + " needs --params FILE");
    if (c == "simulate")
      simulate(o, tool.command_line());
    else if (c == "invert")
      invert(o, tool.command_line());
    else
      fit(o);
  });
}
