// rtw-integrate: acceleration to velocity or displacement, exact over the band (spectral) or by
// the trapezoidal rule, with a zero-phase Butterworth high-pass against drift.
#include "rtw/dsp/channels.hpp"
#include "rtw/dsp/stages.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-integrate [--times 1|2] [--method spectral|trapezoid] [--highpass F] [--order N]\n"
    "                     [--sensor FILE | --sensor-highpass HZ ...] [--allow-short]\n"
    "                     [--channel NAME ...] [--name NAME | --replace] [-i IN] [-o OUT]\n"
    "Integrates in the stream's own domain. spectral, the default: the exact integral\n"
    "1/(i 2 pi f) over the whole band times a zero-phase Butterworth high-pass magnitude at F\n"
    "(--highpass; its default by method and domain below), an FIR by overlap-save. trapezoid:\n"
    "cumulative_trapezoid, then sosfiltfilt with the high-pass at F (0 turns it off).\n"
    "Units follow: m/s^2 -> m/s -> m. Without --channel every channel except 'position'. Each\n"
    "result is appended as NAME_velocity (--times 1) or NAME_displacement (--times 2).\n"
    "--sensor (rtw-sensor(5)) divides by the accelerometer chain's response H(f) first.\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::dsp::keep_freed_memory();
  return rtw::stage::program<rtw::dsp::IntegrateStageOptions>("rtw-integrate", kUsage, argc, argv,
                                                              rtw::dsp::integrate_stage);
}
