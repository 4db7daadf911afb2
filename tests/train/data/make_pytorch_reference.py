#!/usr/bin/python3
"""Writes pytorch_reference.h5 (PyTorch's LSTM, BiLSTM, Conv1d, BatchNorm1d, spectral norm
and a masked WGAN-GP penalty) and pytorch_gru_reference.h5 (GRU, BiGRU): inputs, weights,
outputs and gradients, so that tests/train/test_pytorch_parity.cpp can check mograd against
them without torch.

Run with Debian's torch (python3-torch) and commit the output:
    /usr/bin/python3 tests/train/data/make_pytorch_reference.py [--only gru]
The GRU data has a file (and a seed) of its own so that adding it left the first file as it
was: rerun on another machine, torch draws the same inputs and weights but its outputs and
gradients move by rounding (up to 1e-15), and a committed reference should only change when
what it records does. `--only gru` rewrites just the GRU file.

Everything is float64 and stored in mograd's layouts:
  sequences [B, T, C] (PyTorch's Conv1d wants [B, C, T]: transposed here, not in mograd);
  Linear weight [in, out] = PyTorch's weight.T;
  LSTM w_ih [in, 4H], w_hh [H, 4H] = PyTorch's weight_ih.T, weight_hh.T (gate order i, f, g, o);
  GRU w_ih [in, 3H], w_hh [H, 3H] likewise (gate order r, z, n);
  Conv1d weight [K, Cin, Cout] = PyTorch's weight.permute(2, 1, 0).
Each case's loss is sum(output * grad_output) with a random grad_output that is stored too.
"""
import argparse
import os

import h5py
import torch

torch.set_default_dtype(torch.float64)
HERE = os.path.dirname(os.path.abspath(__file__))


def put(group, name, tensor):
    group.create_dataset(name, data=tensor.detach().numpy())


def seq_to_torch(x):  # [B, T, C] -> [B, C, T]
    return x.transpose(1, 2)


def conv_weight(w):  # PyTorch [Cout, Cin, K] -> mograd [K, Cin, Cout]
    return w.permute(2, 1, 0)


def recurrent_case(f, name, module, bidirectional):
    """module: torch.nn.LSTM or torch.nn.GRU, 2 layers."""
    B, T, I, H, L = 3, 6, 4, 5, 2
    rnn = module(I, H, num_layers=L, batch_first=True, bidirectional=bidirectional)
    x = torch.randn(B, T, I, requires_grad=True)
    y, _ = rnn(x)
    g_out = torch.randn_like(y)
    (y * g_out).sum().backward()
    grp = f.create_group(name)
    grp.attrs.update(batch=B, frames=T, inputs=I, hidden=H, layers=L)
    put(grp, "x", x)
    put(grp, "grad_output", g_out)
    put(grp, "y", y)
    put(grp, "grad_x", x.grad)
    for layer in range(L):
        for suffix in ([""] if not bidirectional else ["", "_reverse"]):
            direction = "forward" if suffix == "" else "reverse"
            key = f"layer{layer}_{direction}"
            for torch_name, ours, transpose in [("weight_ih", "w_ih", True), ("weight_hh", "w_hh", True),
                                                ("bias_ih", "b_ih", False), ("bias_hh", "b_hh", False)]:
                p = getattr(rnn, f"{torch_name}_l{layer}{suffix}")
                put(grp, f"{key}/{ours}", p.t() if transpose else p)
                put(grp, f"{key}/grad_{ours}", p.grad.t() if transpose else p.grad)


def conv_case(f):
    B, T, CI, CO, K = 2, 9, 3, 4, 3
    conv = torch.nn.Conv1d(CI, CO, K, stride=2, padding=1)
    x = torch.randn(B, T, CI, requires_grad=True)
    y = seq_to_torch(conv(seq_to_torch(x)))
    g_out = torch.randn_like(y)
    (y * g_out).sum().backward()
    grp = f.create_group("conv1d")
    grp.attrs.update(stride=2, padding=1, dilation=1, kernel=K)
    for name, t in [("x", x), ("grad_output", g_out), ("y", y), ("grad_x", x.grad), ("weight", conv_weight(conv.weight)),
                    ("grad_weight", conv_weight(conv.weight.grad)), ("bias", conv.bias), ("grad_bias", conv.bias.grad)]:
        put(grp, name, t)


def batch_norm_case(f):
    B, T, C = 4, 5, 3
    bn = torch.nn.BatchNorm1d(C, momentum=0.1, eps=1e-5)
    with torch.no_grad():
        bn.weight.copy_(torch.rand(C) + 0.5)
        bn.bias.copy_(torch.randn(C))
    x = torch.randn(B, T, C, requires_grad=True)
    bn.train()
    y = seq_to_torch(bn(seq_to_torch(x)))
    g_out = torch.randn_like(y)
    (y * g_out).sum().backward()
    bn.eval()
    x_eval = torch.randn(B, T, C)
    y_eval = seq_to_torch(bn(seq_to_torch(x_eval)))
    grp = f.create_group("batch_norm")
    for name, t in [("x", x), ("grad_output", g_out), ("y", y), ("grad_x", x.grad), ("weight", bn.weight),
                    ("bias", bn.bias), ("grad_weight", bn.weight.grad), ("grad_bias", bn.bias.grad),
                    ("running_mean", bn.running_mean), ("running_var", bn.running_var),
                    ("x_eval", x_eval), ("y_eval", y_eval)]:
        put(grp, name, t)


def spectral_conv(ci, co):
    conv = torch.nn.Conv1d(ci, co, 3, stride=2, padding=1)
    return torch.nn.utils.spectral_norm(conv, n_power_iterations=1)


def spectral_norm_case(f):
    B, T, CI, CO = 2, 8, 3, 4
    conv = spectral_conv(CI, CO)
    u0 = conv.weight_u.clone()
    w = conv.weight_orig
    x = torch.randn(B, T, CI, requires_grad=True)
    conv.train()
    y = seq_to_torch(conv(seq_to_torch(x)))
    g_out = torch.randn_like(y)
    (y * g_out).sum().backward()
    grp = f.create_group("spectral_norm")
    for name, t in [("x", x), ("grad_output", g_out), ("y", y), ("grad_x", x.grad), ("weight", conv_weight(w)),
                    ("grad_weight", conv_weight(w.grad)), ("bias", conv.bias), ("grad_bias", conv.bias.grad),
                    ("u_before", u0), ("u_after", conv.weight_u)]:
        put(grp, name, t)


def gradient_penalty_case(f):
    """A critic SN-Conv1d(k3, s2) -> LeakyReLU(0.2) -> flatten -> Linear, and
    L_gp = mean_b (||grad_U D(U) * M||_2 - 1)^2 with a frame mask M [B, T, 1]."""
    B, T, C, H = 2, 8, 3, 4
    conv = spectral_conv(C, H)
    lin = torch.nn.Linear(H * (T // 2), 1)
    u0 = conv.weight_u.clone()
    conv.eval()  # the penalty is evaluated with the critic's u fixed (one iteration below)
    with torch.no_grad():  # one training power iteration, as a training forward would do
        conv.train()
        conv(torch.zeros(1, C, T))
        conv.eval()
    u_used = conv.weight_u.clone()
    U = torch.randn(B, T, C, requires_grad=True)
    mask = (torch.rand(B, T, 1) > 0.3).double()

    def critic(u):
        h = torch.nn.functional.leaky_relu(conv(seq_to_torch(u)), 0.2)  # [B, H, T/2]
        return lin(seq_to_torch(h).reshape(B, -1))

    (g,) = torch.autograd.grad(critic(U).sum(), U, create_graph=True)
    norm = ((g * mask) ** 2).sum(dim=(1, 2)).add(1e-12).sqrt()
    penalty = ((norm - 1) ** 2).mean()
    penalty.backward()
    grp = f.create_group("gradient_penalty")
    # The biases shift ∇_U D not at all (the linear one) or only through LeakyReLU's
    # piecewise-constant slope (the conv one): PyTorch leaves their gradients None, i.e. zero.
    def grad_or_zero(p):
        return p.grad if p.grad is not None else torch.zeros_like(p)

    for name, t in [("u_input", U), ("mask", mask), ("penalty", penalty.reshape(1)), ("conv_weight", conv_weight(conv.weight_orig)),
                    ("grad_conv_weight", conv_weight(conv.weight_orig.grad)), ("conv_bias", conv.bias),
                    ("grad_conv_bias", grad_or_zero(conv.bias)), ("linear_weight", lin.weight.t()),
                    ("grad_linear_weight", lin.weight.grad.t()), ("linear_bias", lin.bias),
                    ("grad_linear_bias", grad_or_zero(lin.bias)),
                    ("sn_u_before", u0), ("sn_u_used", u_used)]:
        put(grp, name, t)


def write(name, seed, cases):
    torch.manual_seed(seed)
    path = os.path.join(HERE, name)
    with h5py.File(path, "w") as f:
        f.attrs["made_by"] = "tests/train/data/make_pytorch_reference.py"
        f.attrs["torch_version"] = str(torch.__version__)
        cases(f)
    print("wrote", path)


def layer_cases(f):
    recurrent_case(f, "lstm", torch.nn.LSTM, bidirectional=False)
    recurrent_case(f, "bilstm", torch.nn.LSTM, bidirectional=True)
    conv_case(f)
    batch_norm_case(f)
    spectral_norm_case(f)
    gradient_penalty_case(f)


def gru_cases(f):
    recurrent_case(f, "gru", torch.nn.GRU, bidirectional=False)
    recurrent_case(f, "bigru", torch.nn.GRU, bidirectional=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=["gru"], help="write only this file")
    args = parser.parse_args()
    if args.only is None:
        write("pytorch_reference.h5", 20211, layer_cases)
    write("pytorch_gru_reference.h5", 20231, gru_cases)


if __name__ == "__main__":
    main()
