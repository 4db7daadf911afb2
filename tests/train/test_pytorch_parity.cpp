// Parity with PyTorch: the same weights and inputs give the same outputs and gradients.
// The reference numbers were made once by data/make_pytorch_reference.py (Debian's
// python3-torch) and committed, so this test needs no torch. All float64. The GRU's are in
// a file of their own (the script says why).
#include <gtest/gtest.h>

#include <functional>
#include <map>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/batch_norm.h"
#include "layers/conv.h"
#include "layers/gru.h"
#include "layers/linear.h"
#include "layers/lstm.h"
#include "layers/losses.h"
#include "layers/spectral_norm.h"
#include "tensor/ops_elementwise.h"
#include "train/io/hdf5_file.h"

namespace mograd {
namespace {

constexpr Dtype f64 = Dtype::f64;
constexpr double kTolerance = 1e-10;
constexpr const char* kLayers = "pytorch_reference.h5";
constexpr const char* kGru = "pytorch_gru_reference.h5";

class PyTorchParity : public ::testing::Test {
 public:
  static h5::File& file(const std::string& name) {
    static std::map<std::string, h5::File> open;
    auto it = open.find(name);
    if (it == open.end()) it = open.emplace(name, h5::File::open(std::string(MOGRAD_TEST_DATA) + "/" + name)).first;
    return it->second;
  }
  static Tensor ref(const std::string& group, const std::string& name, const std::string& in = kLayers) {
    return file(in).read_tensor("/" + group + "/" + name);
  }
  static void expect_matches(const Tensor& ours, const std::string& group, const std::string& name,
                             const std::string& in = kLayers) {
    Tensor theirs = ref(group, name, in);
    ASSERT_EQ(ours.shape(), theirs.shape()) << group << "/" << name;
    EXPECT_LT(max_abs_diff(ours.to(f64), theirs), kTolerance) << group << "/" << name;
  }
  // Overwrites a module's parameter or buffer (by state_dict name) with a reference tensor.
  static void set(Module& m, const std::string& entry, const std::string& group, const std::string& name,
                  const std::string& in = kLayers) {
    m.state_dict().at(entry).copy_from(ref(group, name, in));
  }
};

// A 2-layer recurrent stack (LSTM, GRU; bidirectional or not) with PyTorch's weights, read
// from group `group` of file `in`: output, input gradient and every weight gradient.
template <class Stack> void check_recurrent(const std::string& in, const std::string& group, bool bidirectional, RecurrentImpl impl) {
  using P = PyTorchParity;
  Generator g(1);
  Stack rnn(4, 5, g, {.num_layers = 2, .bidirectional = bidirectional, .impl = impl, .dtype = f64});
  for (int layer = 0; layer < 2; ++layer)
    for (int d = 0; d < (bidirectional ? 2 : 1); ++d) {
      std::string ours = std::to_string(layer) + (d ? "_reverse" : ""), theirs = "layer" + std::to_string(layer) + (d ? "_reverse" : "_forward");
      for (const char* w : {"w_ih", "w_hh", "b_ih", "b_hh"}) P::set(rnn, ours + "." + w, group, theirs + "/" + w, in);
    }
  Var x(P::ref(group, "x", in), true);
  Var y = rnn(x);
  backward(y, Var(P::ref(group, "grad_output", in)));
  P::expect_matches(y.value(), group, "y", in);
  P::expect_matches(x.grad().value(), group, "grad_x", in);
  for (auto& [name, p] : rnn.named_parameters()) {
    std::string layer = name.substr(0, name.find('.')), w = name.substr(name.find('.') + 1);
    bool reverse = layer.find("_reverse") != std::string::npos;
    std::string theirs = "layer" + layer.substr(0, 1) + (reverse ? "_reverse" : "_forward") + "/grad_" + w;
    P::expect_matches(p.grad().value(), group, theirs, in);
  }
}

TEST_F(PyTorchParity, LSTMFused) { check_recurrent<LSTM>(kLayers, "lstm", false, RecurrentImpl::fused); }
TEST_F(PyTorchParity, LSTMComposite) { check_recurrent<LSTM>(kLayers, "lstm", false, RecurrentImpl::composite); }
TEST_F(PyTorchParity, BiLSTMFused) { check_recurrent<LSTM>(kLayers, "bilstm", true, RecurrentImpl::fused); }
TEST_F(PyTorchParity, BiLSTMComposite) { check_recurrent<LSTM>(kLayers, "bilstm", true, RecurrentImpl::composite); }
TEST_F(PyTorchParity, GRUFused) { check_recurrent<GRU>(kGru, "gru", false, RecurrentImpl::fused); }
TEST_F(PyTorchParity, GRUComposite) { check_recurrent<GRU>(kGru, "gru", false, RecurrentImpl::composite); }
TEST_F(PyTorchParity, BiGRUFused) { check_recurrent<GRU>(kGru, "bigru", true, RecurrentImpl::fused); }
TEST_F(PyTorchParity, BiGRUComposite) { check_recurrent<GRU>(kGru, "bigru", true, RecurrentImpl::composite); }

TEST_F(PyTorchParity, Conv1D) {
  Generator g(1);
  Conv1D conv(3, 4, 3, g, {.stride = 2, .padding = 1, .dtype = f64});
  set(conv, "weight", "conv1d", "weight");
  set(conv, "bias", "conv1d", "bias");
  Var x(ref("conv1d", "x"), true);
  Var y = conv(x);
  backward(y, Var(ref("conv1d", "grad_output")));
  expect_matches(y.value(), "conv1d", "y");
  expect_matches(x.grad().value(), "conv1d", "grad_x");
  expect_matches(conv.weight().grad().value(), "conv1d", "grad_weight");
  expect_matches(conv.bias()->grad().value(), "conv1d", "grad_bias");
}

TEST_F(PyTorchParity, BatchNorm1DTrainingThenEval) {
  BatchNorm1D bn(3, {.dtype = f64});
  set(bn, "weight", "batch_norm", "weight");
  set(bn, "bias", "batch_norm", "bias");
  Var x(ref("batch_norm", "x"), true);
  Var y = bn(x);
  backward(y, Var(ref("batch_norm", "grad_output")));
  expect_matches(y.value(), "batch_norm", "y");
  expect_matches(x.grad().value(), "batch_norm", "grad_x");
  StateDict s = bn.state_dict();
  expect_matches(bn.named_parameters()[0].second.grad().value(), "batch_norm", "grad_weight");
  expect_matches(bn.named_parameters()[1].second.grad().value(), "batch_norm", "grad_bias");
  expect_matches(s.at("running_mean"), "batch_norm", "running_mean");
  expect_matches(s.at("running_var"), "batch_norm", "running_var");
  bn.eval();
  expect_matches(bn(Var(ref("batch_norm", "x_eval"))).value(), "batch_norm", "y_eval");
}

TEST_F(PyTorchParity, SpectralNormConv1DTrainingForward) {
  Generator g(1);
  SpectralNorm sn(std::make_shared<Conv1D>(3, 4, 3, g, Conv1DOptions{.stride = 2, .padding = 1, .dtype = f64}), g);
  set(sn, "layer.weight", "spectral_norm", "weight");
  set(sn, "layer.bias", "spectral_norm", "bias");
  set(sn, "u", "spectral_norm", "u_before");
  Var x(ref("spectral_norm", "x"), true);
  Var y = sn(x);  // one power iteration, then the normalised convolution
  backward(y, Var(ref("spectral_norm", "grad_output")));
  expect_matches(sn.u(), "spectral_norm", "u_after");
  expect_matches(y.value(), "spectral_norm", "y");
  expect_matches(x.grad().value(), "spectral_norm", "grad_x");
  expect_matches(sn.weight().grad().value(), "spectral_norm", "grad_weight");
  expect_matches(sn.bias()->grad().value(), "spectral_norm", "grad_bias");
}

TEST_F(PyTorchParity, MaskedGradientPenaltyThroughASpectrallyNormalisedCritic) {
  const std::string G = "gradient_penalty";
  Generator g(1);
  auto sn = std::make_shared<SpectralNorm>(std::make_shared<Conv1D>(3, 4, 3, g, Conv1DOptions{.stride = 2, .padding = 1, .dtype = f64}), g);
  Linear head(4 * 4, 1, g, {.dtype = f64});
  set(*sn, "layer.weight", G, "conv_weight");
  set(*sn, "layer.bias", G, "conv_bias");
  set(*sn, "u", G, "sn_u_before");
  set(head, "weight", G, "linear_weight");
  set(head, "bias", G, "linear_bias");
  {
    NoGradGuard no_grad;  // one training power iteration, as the reference did
    (*sn)(Var(Tensor::zeros({1, 8, 3}, f64)));
  }
  expect_matches(sn->u(), G, "sn_u_used");
  sn->eval();
  Tensor u = ref(G, "u_input");
  auto critic = [&](const Var& x) { return head(reshape(leaky_relu((*sn)(x), 0.2), {u.shape()[0], -1})); };
  Var penalty = gradient_penalty(critic, Var(u), ref(G, "mask"));
  backward(penalty);
  expect_matches(penalty.value().reshape({1}), G, "penalty");
  expect_matches(sn->weight().grad().value(), G, "grad_conv_weight");
  expect_matches(head.weight().grad().value(), G, "grad_linear_weight");
  // The biases do not shape ∇_U D: PyTorch leaves no gradient, mograd none or zeros.
  for (Var* b : {sn->bias(), head.bias()}) {
    if (!b->grad().defined()) continue;
    EXPECT_LT(max_abs_diff(b->grad().value(), Tensor::zeros(b->shape(), f64)), kTolerance);
  }
}

}  // namespace
}  // namespace mograd
