#!/usr/bin/python3
"""PyTorch twins of `mograd bench`'s workloads: the same three models with the same shapes,
losses and optimizer, written as a careful PyTorch user would (eager mode, channels-first
tensors for the convolutions, the fused nn.LSTM wherever the recurrence allows, LSTMCell
where the cleaner's feedback loop does not, grads set to None, torch.no_grad() for
inference). One workload per call, or a stream of them from stdin (--serve, what
bench/compare_models.py uses, so that `import torch` is paid once). Prints one JSON object
per workload:
    {"name", "threads", "median_s", "frames_per_s", "params", "torch", "pools"}
("pools": what ATen's and the BLAS's thread pools report after being held to "threads").
(for stream, median_s is per frame, as mograd's).

What each twin mirrors, file by file (the mograd side):
  cleaner        train/models/cleaner.{h,cpp} (the loop, the residual output),
                 cleaner_loss.cpp, train/cli/bench_workloads.cpp: Adam, clip at 1
  regressor,
  autoencoder    layers/unet.{h,cpp}: BatchNorm1D -> Conv1D k3 -> ELU blocks, maxpool 2,
                 nearest upsampling, [skip, upsampled]; MSE, Adam
  inpaint        train/models/inpaint_{gan,loss,inputs,training}.cpp: BiLSTM G, spectrally
                 normalised critic, hinge L_D + 10 L_gp (double backward), L_G, two Adams
  stream,
  edit-infer,
  inpaint-infer  CleanerStream, EditingSystem::animate, inpaint_take
  lstm, gru,     bench/pytorch_layers.py, at mograd bench's shapes
  conv1d

Alone:  env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE /usr/bin/python3 bench/pytorch_models.py cleaner --threads 1
"""
import argparse
import json
import sys

import torch
import torch.nn as nn
import torch.nn.functional as F

from pytorch_layers import conv1d_step_fn, gru_step_fn, held_to, lstm_step_fn, median_seconds

# The standard rig's sizes (train/face/rig.cpp): 34 blendshapes, 18 distances, 6 of them the
# loss distances; per face group (lower, upper, eyelids) its control distances and channels.
# The parameter counts, checked against mograd's by bench/compare_models.py, catch a drift.
CHANNELS, DISTANCES, LOSS_DISTANCES = 34, 18, 6
GROUPS = ((6, 23), (4, 5), (2, 6))  # (controls, channels): the lower face, the upper face, the eyelids
UNET_WIDTHS = (32, 64, 128)


def uniform(*shape):
    return torch.rand(*shape)


def param_count(*modules):
    return sum(p.numel() for m in modules for p in m.parameters())


# ---- chapter 4: the cleaner ------------------------------------------------------------

class Cleaner(nn.Module):
    """K = 1, variant full, the thesis's derivative output (mograd's default): per step the
    estimate, its previous derivative and the corrective input x_c = (x_i[n+1] − x̂[n]) / Δt,
    standardised; LSTMCells, each with a residual (the first through a learned projection,
    its input being 3·34 wide), dropout on the cell's branch; the derivative σ ⊙ dense(h)."""

    def __init__(self, layers, hidden=128, dropout=0.3):
        super().__init__()
        features = 3 * CHANNELS
        self.cells = nn.ModuleList(nn.LSTMCell(features if l == 0 else hidden, hidden) for l in range(layers))
        self.in_proj = nn.Linear(features, hidden, bias=False)
        self.out = nn.Linear(hidden, CHANNELS)
        self.register_buffer("feature_mean", torch.zeros(features))
        self.register_buffer("feature_inv_std", torch.ones(features))
        self.register_buffer("output_scale", torch.ones(CHANNELS))
        self.dropout = dropout

    def initial_state(self, first):
        return {"estimate": first, "derivative": torch.zeros_like(first), "cells": [None] * len(self.cells)}

    def step(self, s, next_input, dt):
        corrective = (next_input - s["estimate"]) / dt
        x = (torch.cat([s["estimate"], s["derivative"], corrective], 1) - self.feature_mean) * self.feature_inv_std
        for l, cell in enumerate(self.cells):
            h, c = cell(x, s["cells"][l])
            s["cells"][l] = (h, c)
            h = F.dropout(h, self.dropout, self.training)
            x = h + (self.in_proj(x) if l == 0 else x)
        d = self.out(x) * self.output_scale
        s["estimate"] = s["estimate"] + dt * d
        s["derivative"] = d
        return d

    def forward(self, noisy, dt):  # [T, B, M], [T, B, 1] -> estimates [T, B, M], derivatives [T−1, B, M]
        s = self.initial_state(noisy[0])
        estimates, derivatives = [s["estimate"]], []
        for n in range(noisy.shape[0] - 1):
            derivatives.append(self.step(s, noisy[n + 1], dt[n]))
            estimates.append(s["estimate"])
        return torch.stack(estimates), torch.stack(derivatives)


def cleaner_loss(estimates, derivatives, clean, noisy, dt, a, w_der=0.01, w_dis=0.1, alpha_dis=0.8):
    error = clean[1:] - estimates[1:]
    truth = (clean[1:] - clean[:-1]) / dt[:-1]
    to_input = noisy[1:] - estimates[1:]
    dis = ((error.reshape(-1, CHANNELS) @ a) ** 2).mean() + alpha_dis * ((to_input.reshape(-1, CHANNELS) @ a) ** 2).mean()
    return (error ** 2).mean() + w_der * ((derivatives - truth) ** 2).mean() + w_dis * dis


def cleaner_step_fn(batch=32, frames=64, layers=2):
    model = Cleaner(layers).train()
    opt = torch.optim.Adam(model.parameters())
    clean, noisy = uniform(frames, batch, CHANNELS), uniform(frames, batch, CHANNELS)
    dt = torch.full((frames, batch, 1), 1.0 / 60.0)
    a = uniform(CHANNELS, LOSS_DISTANCES)

    def step():
        opt.zero_grad(set_to_none=True)
        cleaner_loss(*model(noisy, dt), clean, noisy, dt, a).backward()
        nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()

    return step, batch * frames, 1, param_count(model)


def stream_step_fn(layers=2, frames_per_repeat=1000):
    model = Cleaner(layers).eval()
    for p in model.parameters():  # trained-like weights, as mograd's (the output starts at 0)
        nn.init.uniform_(p, -0.05, 0.05)
    frames = list(torch.full((frames_per_repeat, 1, CHANNELS), 0.3).unbind(0))  # the capture's frames, [1, M] each
    dt = torch.full((1, 1), 1.0 / 60.0)
    state = {}

    @torch.no_grad()
    def step():
        for frame in frames:
            if not state:
                state.update(model.initial_state(frame))
            else:
                model.step(state, frame, dt)

    return step, frames_per_repeat, frames_per_repeat, param_count(model)


# ---- chapter 5: the U-Net regressor and autoencoder --------------------------------------

def conv_blocks(cin, cout, blocks=2):
    layers = []
    for b in range(blocks):
        c = cin if b == 0 else cout
        layers += [nn.BatchNorm1d(c), nn.Conv1d(c, cout, 3, padding=1), nn.ELU()]
    return nn.Sequential(*layers)


class UNet1D(nn.Module):
    """Channels-first [B, C, T]; layers/unet.h's architecture."""

    def __init__(self, cin, cout, widths=UNET_WIDTHS):
        super().__init__()
        w = widths
        self.down = nn.ModuleList(conv_blocks(cin if l == 0 else w[l - 1], w[l]) for l in range(len(w) - 1))
        self.bottom = conv_blocks(w[-2] if len(w) > 1 else cin, w[-1])
        self.up = nn.ModuleList(conv_blocks(w[l] + w[l + 1], w[l]) for l in range(len(w) - 1))
        self.head = nn.Conv1d(w[0], cout, 3, padding=1)

    def forward(self, x):
        skips = []
        for level in self.down:
            x = level(x)
            skips.append(x)
            x = F.max_pool1d(x, 2)
        x = self.bottom(x)
        for level, skip in reversed(list(zip(self.up, skips))):
            x = level(torch.cat([skip, F.interpolate(x, scale_factor=2, mode="nearest")], 1))
        return self.head(x)


def unet_step_fn(batch=128, frames=64, autoencoder=False):
    controls, outputs = GROUPS[0]
    regressor, ae = UNet1D(controls, outputs).train(), UNet1D(outputs, outputs).train()
    if autoencoder:
        regressor.requires_grad_(False)  # frozen; its BatchNorm statistics still track the data
    opt = torch.optim.Adam((ae if autoencoder else regressor).parameters())
    x, y = uniform(batch, controls, frames), uniform(batch, outputs, frames)

    def step():
        out = regressor(x)
        if autoencoder:
            out = ae(out)
        opt.zero_grad(set_to_none=True)
        F.mse_loss(out, y).backward()
        opt.step()

    return step, batch * frames, 1, param_count(regressor, *([ae] if autoencoder else []))


def edit_inference_fn(frames=202):
    """EditingSystem::animate: per group, its control columns minus their mean, padded by
    repeating the last frame to a multiple of 4, the stacked regressor then the autoencoder."""
    nets, columns, c0 = [], [], 0
    for controls, outputs in GROUPS:
        nets.append((UNet1D(controls, outputs).eval(), UNet1D(outputs, outputs).eval()))
        columns.append(torch.arange(c0, c0 + controls))
        c0 += controls
    distances, mean = uniform(frames, DISTANCES), uniform(DISTANCES)
    padded = (frames + 3) // 4 * 4
    pad_index = torch.arange(padded).clamp(max=frames - 1)

    @torch.no_grad()
    def step():
        out = []
        for (regressor, ae), cols in zip(nets, columns):
            x = (distances[:, cols] - mean[cols])[pad_index].t().unsqueeze(0)  # [1, controls, padded]
            out.append(ae(regressor(x))[0, :, :frames].t())
        return torch.cat(out, 1)

    return step, frames, 1, sum(param_count(r, a) for r, a in nets)


# ---- chapter 6: the inpainting GAN -------------------------------------------------------

class InpaintGenerator(nn.Module):
    def __init__(self, layers=2, hidden=128, dropout=0.3):
        super().__init__()
        self.lstm = nn.LSTM(CHANNELS + 2, hidden, num_layers=layers, bidirectional=True, dropout=dropout,
                            batch_first=True)
        self.out = nn.Linear(2 * hidden, CHANNELS)

    def forward(self, masked, mask, noise):  # [B, T, N], [B, T, 1], [B, T, 1] -> [B, T, N]
        return self.out(self.lstm(torch.cat([masked, mask, noise], 2))[0])


class InpaintCritic(nn.Module):
    """Y [B, T, N + 6] (channels last, as built from G's output) -> [B, 1]: the distance
    columns scaled, four spectrally normalised Conv1d k3 s2 with LeakyReLU(0.2), a Linear."""

    def __init__(self, frames=200, channels=(64, 32, 16, 8), slope=0.2, distance_scale=0.25):
        super().__init__()
        scale = torch.ones(1, 1, CHANNELS + LOSS_DISTANCES)
        scale[..., CHANNELS:] = distance_scale
        self.register_buffer("column_scale", scale)
        convs, cin, t = [], CHANNELS + LOSS_DISTANCES, frames
        for cout in channels:
            convs.append(nn.utils.spectral_norm(nn.Conv1d(cin, cout, 3, stride=2, padding=1)))
            cin, t = cout, (t - 1) // 2 + 1
        self.convs, self.slope = nn.ModuleList(convs), slope
        self.score = nn.Linear(cin * t, 1)

    def forward(self, y):
        h = (y * self.column_scale).transpose(1, 2)
        for conv in self.convs:
            h = F.leaky_relu(conv(h), self.slope)
        return self.score(h.flatten(1))


def critic_input(x, a):
    return torch.cat([x, x @ a], 2)


def gradient_penalty(critic, u, mask):
    u = u.detach().requires_grad_()
    g = torch.autograd.grad(critic(u).sum(), u, create_graph=True)[0] * mask
    return ((torch.sqrt((g ** 2).sum((1, 2)) + 1e-12) - 1.0) ** 2).mean()


def random_frame_mask(batch, frames):
    """1–3 erased segments per sample of 1 + ⌊u²T⌋ frames (inpaint_inputs.cpp)."""
    mask = torch.zeros(batch, frames, 1)
    for b in range(batch):
        for _ in range(int(torch.randint(1, 4, ()))):
            length = min(frames, 1 + int(float(torch.rand(())) ** 2 * frames))
            start = int(torch.randint(0, frames - length + 1, ()))
            mask[b, start:start + length] = 1.0
    return mask


def inpaint_step_fn(batch=32, frames=200, layers=2, alpha_gt=10.0, w_adv=0.05, w_gp=10.0):
    g, d = InpaintGenerator(layers).train(), InpaintCritic(frames).train()
    opt_g, opt_d = torch.optim.Adam(g.parameters()), torch.optim.Adam(d.parameters())
    truth, mask = uniform(batch, frames, CHANNELS), random_frame_mask(batch, frames)
    masked, noise = truth * (1 - mask), torch.randn(batch, frames, 1)
    kept, weight = truth * (1 - mask), mask * (alpha_gt - 1.0) + 1.0
    a = uniform(CHANNELS, LOSS_DISTANCES)

    def step():
        with torch.no_grad():  # the D step does not train G
            fill = g(masked, mask, noise)
        y_gt, y_rec = critic_input(truth, a), critic_input(kept + fill * mask, a)
        t = torch.rand(batch, 1, 1)
        loss_d = (F.relu(1 - d(y_gt)).mean() + F.relu(1 + d(y_rec)).mean()
                  + w_gp * gradient_penalty(d, t * y_gt + (1 - t) * y_rec, mask))
        opt_d.zero_grad(set_to_none=True)
        loss_d.backward()
        opt_d.step()

        fill = g(masked, mask, noise)
        adversarial = (1 - d(critic_input(kept + fill * mask, a))).mean()
        feat = (weight * (fill - truth).abs()).mean()
        dis = (((fill - truth) @ a) ** 2).mean()
        loss_g = w_adv * adversarial + feat + dis
        opt_g.zero_grad(set_to_none=True)
        loss_g.backward()
        opt_g.step()

    return step, batch * frames, 1, param_count(g, d)


def inpaint_inference_fn(frames=200, layers=2):
    g = InpaintGenerator(layers).eval()
    take = uniform(frames, CHANNELS)
    mask = torch.zeros(frames, 1)
    mask[frames // 4:3 * frames // 4] = 1.0
    noise = torch.randn(1, frames, 1)

    @torch.no_grad()
    def step():
        fill = g((take * (1 - mask)).unsqueeze(0), mask.unsqueeze(0), noise)[0]
        return torch.where(mask.bool(), fill, take)

    return step, frames, 1, param_count(g)


# ---- the layers ---------------------------------------------------------------------------

def layer_fn(step_fn):
    """A layer workload at `mograd bench`'s sizes: batch, frames, and the layer's own (hidden
    and layers for the LSTM and GRU, channels and kernel for Conv1d, as `mograd bench
    --hidden/--layers/--channels/--kernel`)."""
    def make(batch=32, frames=64, **shape):
        step, n, module = step_fn(batch, frames, shape)
        return step, n, 1, param_count(module)
    return make


WORKLOADS = {
    "cleaner": cleaner_step_fn,
    "regressor": lambda batch=128, frames=64: unet_step_fn(batch, frames, False),
    "autoencoder": lambda batch=128, frames=64: unet_step_fn(batch, frames, True),
    "inpaint": inpaint_step_fn,
    "lstm": layer_fn(lambda b, t, shape: lstm_step_fn(b, t, shape.get("hidden", 128), shape.get("layers", 1))),
    "gru": layer_fn(lambda b, t, shape: gru_step_fn(b, t, shape.get("hidden", 128), shape.get("layers", 1))),
    "conv1d": layer_fn(lambda b, t, shape: conv1d_step_fn(b, t, shape.get("channels", 128), shape.get("kernel", 3))),
    "stream": stream_step_fn,
    "edit-infer": edit_inference_fn,
    "inpaint-infer": inpaint_inference_fn,
}


def gemm_fn(frames=1024):
    """The BLAS's own peak (OpenBLAS's sgemm), beside mograd's Eigen one."""
    a, b = uniform(frames, frames), uniform(frames, frames)
    return (lambda: torch.mm(a, b)), frames, 1, 0


WORKLOADS["gemm"] = gemm_fn


def measure(request):
    """request: {"name", "threads", "repeats", and the workload's sizes: batch, frames, layers,
    and for the layers hidden, channels, kernel}."""
    pools = held_to(request["threads"])
    torch.manual_seed(0)
    sizes = {k: request[k] for k in ("batch", "frames", "layers", "hidden", "channels", "kernel") if request.get(k)}
    step, frames, units, params = WORKLOADS[request["name"]](**sizes)
    s = median_seconds(step, repeats=request.get("repeats", 15), min_time=0)
    return {"name": request["name"], "threads": request["threads"], "median_s": s / units, "frames_per_s": frames / s,
            "params": params, "torch": str(torch.__version__), "pools": pools}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("name", nargs="?", choices=sorted(WORKLOADS))
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--repeats", type=int, default=15)
    p.add_argument("--batch", type=int)
    p.add_argument("--frames", type=int)
    p.add_argument("--layers", type=int)
    p.add_argument("--serve", action="store_true", help="read one JSON request a line from stdin, answer each")
    args = p.parse_args()
    if args.serve:
        for line in sys.stdin:
            if line.strip():
                print(json.dumps(measure(json.loads(line))), flush=True)
        return
    if not args.name:
        p.error("a workload name, or --serve")
    print(json.dumps(measure(vars(args))), flush=True)


if __name__ == "__main__":
    main()
