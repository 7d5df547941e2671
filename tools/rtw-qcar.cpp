// rtw-qcar: the quarter-car model (paper section 2.1): simulate, invert, fit, params.
#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/qcar/stages.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-qcar params --example\n"
    "       rtw-qcar simulate --params P [--channel NAME] [--method cvode|exact] [--states]\n"
    "                         [--name NAME | --replace]\n"
    "       rtw-qcar invert --params P [--channel NAME] [--method cvode|exact] [--regularize]\n"
    "                       [--name NAME | --replace]\n"
    "       rtw-qcar fit -i both.rtw [--u NAME] [--a NAME] [--params P] [--fix KEY]...\n"
    "                    [--free-scale] [--fit-span S] [-o FITTED]\n"
    "       rtw-qcar fit -i u.rtw --measured a.rtw [--params P] [-o FITTED]\n"
    "The quarter-car model of the vehicle-track interaction. simulate: profile (m) in, the\n"
    "axle-box acceleration (m/s^2) appended as 'aba'. invert: acceleration in, the profile\n"
    "appended as 'profile'. fit: parameters from paired profile and acceleration, written\n"
    "as a parameter file (-o, default standard output).\n";

}  // namespace

int main(int argc, char** argv) {
  namespace q = rtw::qcar;
  rtw::cli::Tool tool("rtw-qcar", kUsage, argc, argv);
  std::vector<std::string> command;
  q::QcarOptions o;
  rtw::stage::Pipe pipe;
  tool.parser().positional(&command, "params|simulate|invert|fit", 1, 1);
  o.register_on(tool.parser());
  tool.parser().input(&pipe.input);
  tool.parser().output(&pipe.output);
  return tool.run([&] {
    const std::string& c = command[0];
    if (c != "fit" &&
        (o.fit.fixed != q::FitOptions{}.fixed || o.fit.free_scale || !o.bounds.empty()))
      throw rtw::UsageError("--fix, --free-scale and --bounds are for fit");
    if (c != "simulate" && o.states) throw rtw::UsageError("--states is for simulate");
    if (c != "invert" && o.invert.regularize) throw rtw::UsageError("--regularize is for invert");
    if (c == "params" || c == "fit") {
      if (c == "params" && !o.example) throw rtw::UsageError("params: give --example");
      const std::string text = c == "params" ? q::example_params() : q::fit_streams(pipe.input, o);
      rtw::Output out(pipe.output);
      out.write(text);
      out.commit();
      return;
    }
    if (c != "simulate" && c != "invert")
      throw rtw::UsageError("unknown command '" + c + "' (params, simulate, invert, fit)");
    if (o.params.empty()) throw rtw::UsageError(c + " needs --params FILE");
    const q::QuarterCarParams p = q::read_params(o.params, o.allow_negative);
    auto stage = c == "simulate" ? q::simulate_stage(p, o) : q::invert_stage(p, o);
    pipe.history = tool.command_line();
    rtw::stage::run(*stage, pipe);
  });
}
