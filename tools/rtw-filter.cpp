// rtw-filter: Butterworth filtering, zero-phase (scipy.signal.sosfiltfilt) or causal (sosfilt).
#include "rtw/dsp/channels.hpp"
#include "rtw/dsp/stages.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-filter (--bandpass LO HI | --lowpass F | --highpass F | --bandstop LO HI)\n"
    "                  [--order N] [--causal] [--pad odd|even|constant|none] [--padlen N]\n"
    "                  [--allow-short] [--channel NAME ...] [-i IN] [-o OUT]\n"
    "Digital Butterworth filter (bilinear transform with prewarping, second-order sections).\n"
    "Frequencies in Hz (time domain) or cycles per metre (space domain). Default zero-phase,\n"
    "equal to scipy.signal.sosfiltfilt(butter(N, Wn, btype, fs=rate, output='sos'), x);\n"
    "--causal equals sosfilt with zero initial state. Without --channel every channel except\n"
    "one named 'position' is filtered; the others pass through untouched.\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::dsp::keep_freed_memory();
  return rtw::stage::program<rtw::dsp::FilterOptions>("rtw-filter", kUsage, argc, argv,
                                                      rtw::dsp::filter_stage);
}
