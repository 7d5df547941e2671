// rtw-qcar: the quarter-car model (paper section 2.1): simulate, invert, fit, params.
#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/qcar/stages.hpp"

namespace {

const char* kParams = "Usage: rtw-qcar params --example\n";
const char* kSimulate =
    "Usage: rtw-qcar simulate --params P [--channel NAME] [--method cvode|exact] [--states]\n"
    "                         [--name NAME | --replace] [-i IN] [-o OUT]\n";
const char* kInvert =
    "Usage: rtw-qcar invert --params P [--channel NAME] [--method cvode|exact] [--regularize]\n"
    "                       [--name NAME | --replace] [-i IN] [-o OUT]\n";
const char* kSmooth =
    "Usage: rtw-qcar smooth --params P [--prior F] [--channel NAME] [--speed-channel NAME]\n"
    "                       [--lag S] [--name NAME | --replace] [-i IN] [-o OUT]\n";
const char* kFit =
    "Usage: rtw-qcar fit -i both.rtw [--u NAME] [--a NAME] [--params P] [--fix KEY]...\n"
    "                    [--free-scale] [--fit-span S] [-o FITTED]\n"
    "       rtw-qcar fit -i u.rtw --measured a.rtw [--params P] [-o FITTED]\n"
    "       rtw-qcar fit --output-only -i journey.rtw [--aba NAME] [--speed NAME] [--sensor FILE]\n"
    "                    [--journeys FILE...] [--prior F] [--prior-out FILE] [-o FITTED]\n";
const char* kDescription =
    "The quarter-car model of the vehicle-track interaction. simulate: profile (m) in, the\n"
    "axle-box acceleration (m/s^2) appended as 'aba'. invert: acceleration in, the profile\n"
    "appended as 'profile'. smooth: acceleration and speed in, the Kalman/RTS smoother's\n"
    "profile and its posterior SD appended as 'profile' and 'profile_sd'. fit: parameters from\n"
    "paired profile and acceleration, written as a parameter file (-o, default standard\n"
    "output); --output-only: from the acceleration and the speed alone, with the profile\n"
    "prior's level and the noise density.\n";

// The command's synopsis as a continuation of the program's ("Usage: " becomes spaces).
std::string continued(const std::string& usage) {
  return "       " + usage.substr(7);
}

}  // namespace

int main(int argc, char** argv) {
  namespace q = rtw::qcar;
  const std::string usage = std::string(kParams) + continued(kSimulate) + continued(kInvert) +
                            continued(kSmooth) + continued(kFit) + kDescription;
  rtw::cli::Tool tool("rtw-qcar", usage, argc, argv);
  q::QcarOptions o;
  rtw::stage::Pipe pipe;
  auto command = [&](const char* name, q::Command c, const std::string& text) {
    tool.parser().subcommand(name, text + kDescription, [&](rtw::cli::Parser& p) {
      o.register_on(p, c);
      if (c != q::Command::params) p.input(&pipe.input);
      p.output(&pipe.output);
    });
  };
  command("params", q::Command::params, kParams);
  command("simulate", q::Command::simulate, kSimulate);
  command("invert", q::Command::invert, kInvert);
  command("smooth", q::Command::smooth, kSmooth);
  command("fit", q::Command::fit, kFit);
  return tool.run([&] {
    const std::string& c = tool.parser().command();
    if (c == "params" || c == "fit") {
      if (c == "params" && !o.example) throw rtw::UsageError("params: give --example");
      const std::string text = c == "params" ? q::example_params() : q::fit_streams(pipe.input, o);
      rtw::Output out(pipe.output);
      out.write(text);
      out.commit();
      return;
    }
    pipe.history = tool.command_line();
    if (c == "smooth") {
      auto stage = q::smooth_stage(q::smoother_model(o), o);
      rtw::stage::run(*stage, pipe);
      return;
    }
    if (o.params.empty()) throw rtw::UsageError(c + " needs --params FILE");
    const q::QuarterCarParams p = q::read_params(o.params, o.allow_negative);
    auto stage = c == "simulate" ? q::simulate_stage(p, o) : q::invert_stage(p, o);
    rtw::stage::run(*stage, pipe);
  });
}
