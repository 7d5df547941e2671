// A stack of 1-D convolutions with 'same' zero padding (paper section 3.3): the building block
// of the encoder (ABA -> profile) and the decoder (profile -> ABA). Forward and backward passes
// are written over Eigen as im2col + one matrix product per layer.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace rtw::nn {

enum class Activation { linear, tanh, relu, elu, gelu };

// Throws std::invalid_argument for an unknown name.
Activation parse_activation(const std::string& name);
std::string to_string(Activation a);

// One convolution: output channels, kernel size (odd), dilation.
struct LayerSpec {
  int channels = 1, kernel = 1, dilation = 1;
  bool operator==(const LayerSpec&) const = default;
};

// "16:9:1,16:9:2,1:9:1" (channels:kernel:dilation per layer; the last layer must have one
// channel, it is the linear output layer). Throws std::invalid_argument with the reason.
std::vector<LayerSpec> parse_arch(const std::string& text);
std::string format_arch(const std::vector<LayerSpec>& specs);

// Signals are time x channels, column-major: each channel is contiguous in time, so im2col is a
// set of shifted copies.
template <typename S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S>
using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;

template <typename S>
struct Conv1d {
  int in = 1, out = 1, kernel = 1, dilation = 1;
  Activation act = Activation::linear;
  // out x (in * kernel); column c * kernel + j is tap j of input channel c, so the row-major
  // flattening is PyTorch's Conv1d weight layout (out, in, kernel).
  Mat<S> w;
  Vec<S> b;
  // Samples of context each side ('same' padding): (kernel - 1) / 2 * dilation.
  int half() const { return (kernel - 1) / 2 * dilation; }
  Eigen::Index parameter_count() const { return w.size() + b.size(); }
};

// A linear path beside the convolution stack (issue 15): a long FIR from the network's input
// channel to its output, y[i] = bias + sum_j g[j] x[i + lead - j], x zero outside the signal.
// It can represent the linear optimum (the Wiener filter the encoder's path is initialised
// from, or the second difference a = d^2u/dt^2 of eq. 9 for the decoder's) while the stack
// learns the residual. Long paths run by FFT (OpenCV's DFT), short ones directly.
template <typename S>
struct LinearPath {
  Vec<S> g;  // taps
  S bias = 0;
  int lead = 0;
  int taps() const { return static_cast<int>(g.size()); }
  // Samples of input before and after an output sample that it depends on.
  int left() const { return taps() - 1 - lead; }
  int right() const { return lead; }
  // Outputs [off, off + n) of the path over x (rows; column 0), x zero outside [0, x.rows()).
  Vec<S> apply(const Mat<S>& x, Eigen::Index off, Eigen::Index n) const;
  // Adds dL/dg (taps, then bias) to grad and, if dx is given, dL/dx to it (x.rows() rows).
  void backward(const Mat<S>& x, Eigen::Index off, const Vec<S>& dy, S* grad, Mat<S>* dx) const;
};

// What the backward pass needs from the forward pass.
template <typename S>
struct Tape {
  std::vector<Mat<S>> inputs;  // input of each layer
  std::vector<Mat<S>> pre;     // pre-activation of each layer
  Mat<S> output;
  // The rows computed (forward_rows): outputs [off, off + n) of an input of `rows` rows, the
  // stack run on input rows [stack_begin, stack_begin + inputs[0].rows()).
  Eigen::Index rows = 0, off = 0, n = 0, stack_begin = 0;
  Mat<S> x;  // the whole input, for the linear path
};

template <typename S>
class Network {
 public:
  Network() = default;
  // Hidden layers use `act`, the last layer is linear. Weights are zero until set.
  Network(int in_channels, const std::vector<LayerSpec>& specs, Activation act);

  const std::vector<Conv1d<S>>& layers() const { return layers_; }
  std::vector<Conv1d<S>>& layers() { return layers_; }
  const std::vector<LayerSpec>& specs() const { return specs_; }
  Activation activation() const { return act_; }
  int in_channels() const { return in_channels_; }
  Eigen::Index parameter_count() const;
  // Samples of input each side that an output sample depends on.
  int receptive_half() const;
  // The same for the convolution stack alone.
  int stack_half() const;

  // The linear path, if any (none in the paper's plain architecture).
  bool has_linear() const { return linear_.taps() > 0; }
  const LinearPath<S>& linear() const { return linear_; }
  // Sets the path (taps > 0; a single-channel network). Its parameters follow the layers'.
  void set_linear(LinearPath<S> path);

  // Parameters flattened layer by layer, each as weight (out, in, kernel) then bias.
  void get_parameters(S* dst) const;
  void set_parameters(const S* src);

  // x: T x in_channels -> T x out_channels ('same' zero padding at both ends).
  Mat<S> forward(const Mat<S>& x) const;
  void forward(const Mat<S>& x, Tape<S>& tape) const;
  // Output rows [off, off + n) of forward(x), computing only what they need (the stack on
  // those rows and stack_half() each side). The output is tape.output (n rows).
  void forward_rows(const Mat<S>& x, Eigen::Index off, Eigen::Index n, Tape<S>& tape) const;
  Mat<S> forward_rows(const Mat<S>& x, Eigen::Index off, Eigen::Index n) const;
  // Adds dL/dparameters to grad (parameter order) and returns dL/dx (the input's rows), given
  // dL/doutput of the rows computed.
  Mat<S> backward(const Tape<S>& tape, const Mat<S>& dout, S* grad) const;

 private:
  int in_channels_ = 1;
  Activation act_ = Activation::tanh;
  std::vector<LayerSpec> specs_;
  std::vector<Conv1d<S>> layers_;
  LinearPath<S> linear_;
};

// Whether the float forward pass uses the AVX2 + FMA direct convolution (chosen at run time
// where the CPU has it; RTW_NO_AVX2=1 in the environment turns it off). Otherwise, and for
// double, im2col + Eigen's matrix product. Tests switch it to compare the two paths.
bool simd_forward();
void set_simd_forward(bool on);

// The layer operations, exposed for the gradient checks.
template <typename S>
void im2col(const Mat<S>& x, int kernel, int dilation, Mat<S>& col);
template <typename S>
Mat<S> conv_forward(const Conv1d<S>& layer, const Mat<S>& x, Mat<S>* pre = nullptr);
// dout is dL/d(output of layer); adds to dw (out x in*kernel) and db, returns dL/dx.
template <typename S>
Mat<S> conv_backward(const Conv1d<S>& layer, const Mat<S>& x, const Mat<S>& pre, const Mat<S>& dout,
                     Mat<S>& dw, Vec<S>& db);
template <typename S>
void activate(Activation a, const Mat<S>& pre, Mat<S>& out);

}  // namespace rtw::nn
