// rtw-calibrate: an SD model for an estimator's NAME_sd, fitted on journeys with a reference.
#include "rtw/cli/cli.hpp"
#include "rtw/trust/calibrate.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-calibrate --input NAME --reference NAME [--estimate NAME] [-o MODEL]\n"
    "                     ESTIMATE:REFERENCE...\n"
    "Fits the SD model (rtw-sd(5)) an estimator's --sd-model reads: the predicted standard\n"
    "deviation of the estimate's error from the local power of its input and of itself, by the\n"
    "Gaussian likelihood of the errors in windows where the estimate is valid.\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-calibrate", kUsage, argc, argv);
  rtw::trust::CalibrateOptions o;
  o.register_on(tool.parser());
  return tool.run([&] { rtw::trust::write_sd_model(o.output, rtw::trust::calibrate(o)); });
}
