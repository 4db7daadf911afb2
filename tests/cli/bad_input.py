#!/usr/bin/python3
"""What mograd rejects: a table of malformed inputs, each driven through the real program.

Usage: bad_input.py MOGRAD WORKDIR

Every malformed file is made here, from a valid dataset, CSV and checkpoint the program
itself wrote (h5py for HDF5, plain text for CSV). For each row of CASES the program must
- exit non-zero, by itself (not by a signal: a crash) and within TIMEOUT s (not hang),
- print one error line on stderr that matches the row's pattern (the file, the place in it,
  what was expected),
- leave no output: the output path does not exist afterwards, or an existing one is
  byte for byte what it was, and no temporary file is left beside it.
docs/reliability.md's "What mograd rejects" lists the same rows with the messages as printed.
"""
import os
import re
import shutil
import subprocess
import sys

import h5py
import numpy as np

TIMEOUT = 60

mograd, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
os.chdir(work)


def run(*args, env=None):
    return subprocess.run([mograd, "--threads", "1", *args], capture_output=True, text=True, timeout=TIMEOUT,
                          env=dict(os.environ, **(env or {})))


def must(*args):
    r = run(*args)
    if r.returncode != 0:
        sys.exit(f"set-up failed: mograd {' '.join(args)}\n{r.stderr}")
    return r.stdout


# Valid inputs, from the program itself.
must("synth", "--preset", "demo", "--out", "good.h5")
must("train", "cleaner", "--data", "good.h5", "--out", "cleaner.h5", "--epochs", "1", "--hidden", "4", "--layers", "1",
     "--batches-per-epoch", "1", "--quiet")
must("train", "regressor", "--data", "good.h5", "--out", "regressor.h5", "--epochs", "1", "--widths", "4,4,4",
     "--blocks", "1", "--quiet")
# A GAN, for its resumes.
GAN = ["--group", "", "--frames", "48", "--hidden", "4", "--layers", "1", "--batch", "8"]
must("train", "inpaint", "--data", "good.h5", "--out", "gan.h5", "--epochs", "1", "--batches-per-epoch", "1", "--quiet",
     *GAN)
with h5py.File("good.h5", "r") as f:
    seq = next(s for s in f["sequences"] if "noisy" in f["sequences"][s])
    channels = [c.decode() if isinstance(c, bytes) else c for c in f["channels"][()]]
must("export", "--in", "good.h5", "--seq", seq, "--out", "good.csv", "--layout", "llf")
os.makedirs("a_directory.h5")
open("empty.h5", "wb").close()
open("empty.csv", "wb").close()
with open("text.h5", "w") as f:
    f.write("this is not an HDF5 file\n")


def edited(name, edit, source="good.h5"):
    """A copy of `source` changed by edit(h5py file)."""
    shutil.copy(source, name)
    with h5py.File(name, "r+") as f:
        edit(f)
    return name


def replace(f, path, data, **kw):
    if path in f:
        del f[path]
    f.create_dataset(path, data=data, **kw)


def truncated(name, source, fraction=0.5):
    data = open(source, "rb").read()
    with open(name, "wb") as f:
        f.write(data[: int(len(data) * fraction)])
    return name


S = f"/sequences/{seq}"
with h5py.File("good.h5", "r") as f:
    clean = f[S + "/clean"][()]
T, C = clean.shape

truncated("truncated.h5", "good.h5")
truncated("truncated_model.h5", "cleaner.h5", 0.8)
edited("int_clean.h5", lambda f: replace(f, S + "/clean", clean.astype(np.int32)))
edited("string_clean.h5", lambda f: replace(f, S + "/clean", np.full((T, C), b"x")))
edited("rank1_clean.h5", lambda f: replace(f, S + "/clean", clean.reshape(-1)))
edited("rank3_clean.h5", lambda f: replace(f, S + "/clean", clean.reshape(T, C, 1)))
edited("few_channels.h5", lambda f: replace(f, S + "/clean", clean[:, :-1]))
nan = clean.copy()
nan[3, 5] = np.nan
edited("nan_clean.h5", lambda f: replace(f, S + "/clean", nan))
edited("inf_noisy.h5", lambda f: f[S + "/noisy"].__setitem__((7, 2), np.inf))
edited("nan_time.h5", lambda f: replace(f, S + "/time", np.where(np.arange(T) == 4, np.nan, np.arange(T) / 30.0)))
edited("huge_fps.h5", lambda f: f[S].attrs.__setitem__("fps", 1e19))
edited("zero_fps.h5", lambda f: f[S].attrs.__setitem__("fps", 0.0))
edited("backwards_time.h5", lambda f: replace(f, S + "/time", np.arange(T, dtype=np.float64)[::-1] / 30.0))
# Declared sizes far beyond the file: HDF5 keeps unwritten chunks implicit, so a file of a few
# kB can declare terabytes (and gigabytes that an allocation would accept).
edited("huge_clean.h5", lambda f: (f.__delitem__(S + "/clean"),
                                   f.create_dataset(S + "/clean", shape=(2**40, C), dtype="f4", chunks=(1, C))))
edited("large_clean.h5", lambda f: (f.__delitem__(S + "/clean"),
                                    f.create_dataset(S + "/clean", shape=(2**25, C), dtype="f4", chunks=(1, C))))
edited("huge_channels.h5", lambda f: (f.__delitem__("/channels"),
                                      f.create_dataset("/channels", shape=(2**40,), dtype=h5py.string_dtype(),
                                                       chunks=(1,))))
renamed = [("jawOpenX" if c == "jawOpen" else c) for c in channels]
edited("renamed_channels.h5", lambda f: replace(f, "/channels", np.array(renamed, dtype=h5py.string_dtype())))
edited("no_format.h5", lambda f: f.attrs.__delitem__("format"))
with h5py.File("cleaner.h5", "r") as f:
    weight = "weights/" + sorted(f["weights"].keys())[0]
edited("missing_weight.h5", lambda f: f.__delitem__(weight), source="cleaner.h5")
edited("wrong_shape_weight.h5", lambda f: replace(f, weight, np.zeros((2, 3), "f4")), source="cleaner.h5")
edited("nan_weight.h5", lambda f: f[weight].__setitem__(0, np.nan), source="cleaner.h5")
edited("no_config.h5", lambda f: f["config"].attrs.__delitem__("cleaner.channels"), source="cleaner.h5")
edited("dup_channel.h5", lambda f: f["config"].attrs.__setitem__(
    "cleaner.channels", ",".join([channels[0], channels[0]] + channels[2:])), source="cleaner.h5")

# Resumes: a cleaner's last checkpoint with one thing wrong (the output named is that file,
# which must be left as it was).
with h5py.File("cleaner.last.h5", "r") as f:
    sq = sorted(k for k in f["optimizer"] if k.startswith("adam.exp_avg_sq."))[0]
    param_step = sorted(k for k in f["optimizer"] if k.startswith("adam.step."))[0]


def last_checkpoint(name, edit, model="cleaner"):
    shutil.copy(model + ".log.csv", name + ".log.csv")
    return edited(name + ".last.h5", edit, source=model + ".last.h5")


last_checkpoint("nan_adam", lambda f: f["optimizer/" + sq].__setitem__(0, np.nan))
last_checkpoint("negative_adam", lambda f: f["optimizer/" + sq].__setitem__(0, -1.0))
last_checkpoint("steps_adam", lambda f: replace(f, "optimizer/" + param_step, np.float64(1e6)))
last_checkpoint("step_mismatch", lambda f: f.attrs.__setitem__("step", 7))
last_checkpoint("negative_epoch", lambda f: f.attrs.__setitem__("epoch", -5))
last_checkpoint("zero_rng", lambda f: replace(f, "/rng", np.zeros(6, np.uint64)))
last_checkpoint("bad_best", lambda f: f["config"].attrs.__setitem__("run.best_val", "abc"))
last_checkpoint("dup_resume", lambda f: f["config"].attrs.__setitem__(
    "cleaner.channels", ",".join([channels[0], channels[0]] + channels[2:])))
# The dataset's channels in another order (names and columns swapped alike): the same data,
# which a resumed model would read relabelled.
last_checkpoint("reordered_run", lambda f: None)
last_checkpoint("reordered_gan", lambda f: None, "gan")
shutil.copytree("regressor.runs", "regressor_reordered.runs")
with h5py.File("gan.last.h5", "r") as f:
    gan_sq = sorted(k for k in f["optimizer"] if k.startswith("gen.adam.exp_avg_sq."))[0]
last_checkpoint("nan_gan", lambda f: f["optimizer/" + gan_sq].__setitem__(0, np.nan), "gan")


def swap_first_two(f):
    replace(f, "/channels", np.array([channels[1], channels[0]] + channels[2:], dtype=h5py.string_dtype()))
    for s in f["sequences"]:
        for track in ("clean", "noisy"):
            if track in f["sequences"][s]:
                x = f["sequences"][s][track][()]
                x[:, [0, 1]] = x[:, [1, 0]]
                f["sequences"][s][track][...] = x


edited("reordered.h5", swap_first_two)

# CSV: the valid Live Link Face export, with one thing wrong.
lines = open("good.csv").read().splitlines()
header = lines[0].split(",")


def csv_variant(name, row, cells):
    out = list(lines)
    out[row] = ",".join(cells(out[row].split(",")))
    with open(name, "w") as f:
        f.write("\n".join(out) + "\n")
    return name


csv_variant("ragged.csv", 3, lambda c: c[:-2])
jaw = next(i for i, h in enumerate(header) if h.lower() == "jawopen")  # a rig channel (others are skipped)
csv_variant("nonnumeric.csv", 4, lambda c: c[:jaw] + ["abc"] + c[jaw + 1:])
csv_variant("nan.csv", 4, lambda c: c[:jaw] + ["nan"] + c[jaw + 1:])
csv_variant("backwards.csv", 5, lambda c: [lines[2].split(",")[0]] + c[1:])
csv_variant("bad_timecode.csv", 2, lambda c: ["10:61:00:00.000"] + c[1:])
csv_variant("bad_count.csv", 2, lambda c: c[:1] + ["60"] + c[2:])
with open("no_jaw.csv", "w") as f:
    f.write("\n".join(",".join(c for i, c in enumerate(l.split(",")) if i != jaw) for l in lines) + "\n")
with open("binary.csv", "wb") as f:
    f.write(b"Timecode,JawOpen\n\x00\x01\x02")

# Finite time stamps so far apart (1e300 s) that the cleaner's estimate overflows: nothing
# that is not finite may reach the output, a plain CSV or a dataset.
with open("huge_time.csv", "w") as f:
    f.write("time," + ",".join(header[2:]) + "\n")
    for i, l in enumerate(lines[1:50]):
        f.write(f"{(i + 1) * 1e300:.17g}," + ",".join(l.split(",")[2:]) + "\n")
edited("huge_time.h5", lambda f: [replace(f[f"/sequences/{s}"], "time", (np.arange(f[f"/sequences/{s}/clean"].shape[0]) + 1)
                                          * 1e300) for s in f["sequences"]])

# An existing output that a failing command must leave as it was.
with open("kept.csv", "w") as f:
    f.write("previous output\n")
shutil.copy("good.h5", "kept.h5")
shutil.copy("regressor.h5", "wrong.last.h5")
shutil.copy("nan_weight.h5", "poisoned.last.h5")

# The architecture cleaner.h5 was trained with, which its resumes must repeat.
SMALL = ["--hidden", "4", "--layers", "1"]
# name, command, pattern the error line must match, output path[, environment]
CASES = [
    ("missing file", ["info", "nothing.h5"], r"nothing\.h5: no such file", None),
    ("missing model", ["clean", "--model", "nothing.h5", "--in", "good.h5", "--out", "o1.h5"], r"nothing\.h5", "o1.h5"),
    ("missing CSV", ["import", "--csv", "nothing.csv", "--out", "o2.h5"], r"nothing\.csv", "o2.h5"),
    ("empty HDF5 file", ["info", "empty.h5"], r"empty\.h5: not an HDF5 file", None),
    ("empty model", ["clean", "--model", "empty.h5", "--in", "good.h5", "--out", "o3.h5"], r"empty\.h5: not an HDF5 file", "o3.h5"),
    ("empty CSV", ["import", "--csv", "empty.csv", "--out", "o4.h5"], r"empty\.csv: the file is empty", "o4.h5"),
    ("text as HDF5", ["info", "text.h5"], r"text\.h5: not an HDF5 file", None),
    ("directory as dataset", ["info", "a_directory.h5"], r"a_directory\.h5: is a directory, expected an HDF5 file", None),
    ("directory as CSV", ["import", "--csv", "a_directory.h5", "--out", "o5.h5"], r"a_directory\.h5: is a directory", "o5.h5"),
    ("truncated dataset", ["info", "truncated.h5"], r"truncated\.h5: .*truncated", None),
    ("truncated dataset, training", ["train", "cleaner", "--data", "truncated.h5", "--out", "o6.h5", "--epochs", "1"],
     r"truncated\.h5: .*truncated", "o6.h5"),
    ("truncated checkpoint", ["clean", "--model", "truncated_model.h5", "--in", "good.h5", "--out", "o7.h5"],
     r"truncated_model\.h5: .*truncated", "o7.h5"),
    ("not a mograd dataset", ["info", "no_format.h5"], r"no_format\.h5: /: missing attribute 'format'", None),
    ("a dataset as the model", ["clean", "--model", "good.h5", "--in", "good.h5", "--out", "o8.h5"],
     r"good\.h5: not a mograd checkpoint", "o8.h5"),
    ("integer values", ["info", "int_clean.h5"], rf"int_clean\.h5: {S}/clean: expected float32 or float64 values, found 32-bit integers", None),
    ("string values", ["info", "string_clean.h5"], rf"string_clean\.h5: {S}/clean: expected float32 or float64 values, found strings", None),
    ("rank 1", ["info", "rank1_clean.h5"], rf"rank1_clean\.h5: {S}/clean: expected rank 2 \(\[T, C\].*found rank 1", None),
    ("rank 3", ["info", "rank3_clean.h5"], rf"rank3_clean\.h5: {S}/clean: expected rank 2 .*found rank 3", None),
    ("channel count", ["info", "few_channels.h5"], rf"few_channels\.h5: {S}/clean: expected {C} channels", None),
    ("NaN value", ["info", "nan_clean.h5"], rf"nan_clean\.h5: {S}/clean: expected finite values, found nan at frame 3, channel 5", None),
    ("Inf value", ["train", "cleaner", "--data", "inf_noisy.h5", "--out", "o9.h5"],
     rf"inf_noisy\.h5: {S}/noisy: expected finite values, found inf at frame 7, channel 2", "o9.h5"),
    ("a frame rate of 1e19", ["train", "cleaner", "--data", "huge_fps.h5", "--out", "o42.h5"],
     rf"huge_fps\.h5: {S}: attribute 'fps' should be a frame rate in \(0, 10000\] frames per second, found 1e\+19",
     "o42.h5"),
    ("a frame rate of 0", ["info", "zero_fps.h5"],
     rf"zero_fps\.h5: {S}: attribute 'fps' should be a frame rate in \(0, 10000\] frames per second, found 0$", None),
    ("NaN time stamp", ["info", "nan_time.h5"], rf"nan_time\.h5: {S}/time: expected finite values, found nan at frame 4", None),
    ("time going backwards", ["info", "backwards_time.h5"], rf"backwards_time\.h5: {S}/time: expected strictly increasing", None),
    ("huge declared size", ["info", "huge_clean.h5"], rf"huge_clean\.h5: {S}/clean: declares", None),
    ("large declared size", ["clean", "--model", "cleaner.h5", "--in", "large_clean.h5", "--out", "o10.h5"],
     rf"large_clean\.h5: {S}/clean: declares", "o10.h5"),
    ("huge channel list", ["info", "huge_channels.h5"], r"huge_channels\.h5: /channels: declares", None),
    ("channels unlike the model's", ["clean", "--model", "cleaner.h5", "--in", "renamed_channels.h5", "--out", "o11.h5"],
     r"jawOpen", "o11.h5"),
    ("a regressor given to clean", ["clean", "--model", "regressor.h5", "--in", "good.h5", "--out", "o12.h5"],
     r"regressor\.h5: .*expected a 'cleaner' model", "o12.h5"),
    ("a regressor to resume a cleaner from", ["train", "cleaner", "--data", "good.h5", "--out", "wrong.h5", "--resume"],
     r"wrong\.last\.h5: this checkpoint is a 'regressor' model, expected a 'cleaner' model", "wrong.h5"),
    ("a cleaner given to edit", ["edit", "--model", "cleaner.h5", "--in", "good.csv", "--controls", "mouth_open*2",
                                 "--out", "o13.csv"], r"cleaner\.h5: ", "o13.csv"),
    ("a missing weight", ["clean", "--model", "missing_weight.h5", "--in", "good.h5", "--out", "o14.h5"],
     r"missing_weight\.h5: /weights: holds \d+ entries, the header declares \d+", "o14.h5"),
    ("a weight of the wrong shape", ["clean", "--model", "wrong_shape_weight.h5", "--in", "good.h5", "--out", "o15.h5"],
     r"wrong_shape_weight\.h5: \[load_state_dict\] '.+' is \[2, 3\] float32 in the saved state, the model has \[", "o15.h5"),
    ("a NaN weight", ["clean", "--model", "nan_weight.h5", "--in", "good.h5", "--out", "o26.h5"],
     rf"nan_weight\.h5: /{weight}: expected finite values, found nan at element 0", "o26.h5"),
    ("a NaN weight, resumed", ["train", "cleaner", "--data", "good.h5", "--out", "poisoned.h5", "--resume"],
     rf"poisoned\.last\.h5: /{weight}: expected finite values", "poisoned.h5"),
    ("a checkpoint without its config", ["clean", "--model", "no_config.h5", "--in", "good.h5", "--out", "o27.h5"],
     r"no_config\.h5: config has no 'cleaner\.channels'", "o27.h5"),
    ("a channel listed twice in a model", ["clean", "--model", "dup_channel.h5", "--in", "good.csv", "--out", "o28.csv"],
     rf"dup_channel\.h5: config 'cleaner\.channels' lists '{channels[0]}' twice \(items 1 and 2 of {C}\)", "o28.csv"),
    ("a channel listed twice, resumed", ["train", "cleaner", "--data", "good.h5", "--out", "dup_resume.h5", "--resume", *SMALL],
     rf"dup_resume\.last\.h5: config 'cleaner\.channels' lists '{channels[0]}' twice", "dup_resume.last.h5"),
    ("NaN in Adam's state, resumed", ["train", "cleaner", "--data", "good.h5", "--out", "nan_adam.h5", "--resume", *SMALL],
     rf"nan_adam\.last\.h5: /optimizer: \[adam\] load_state_dict: '{sq}' holds nan at element 0 of \d+, "
     r"expected finite values", "nan_adam.last.h5"),
    ("a negative mean of squares, resumed", ["train", "cleaner", "--data", "good.h5", "--out", "negative_adam.h5",
     "--resume", *SMALL], rf"negative_adam\.last\.h5: /optimizer: \[adam\] load_state_dict: '{sq}' holds -1 at element 0 .*"
     r"expected values >= 0", "negative_adam.last.h5"),
    ("more parameter updates than steps, resumed", ["train", "cleaner", "--data", "good.h5", "--out", "steps_adam.h5",
     "--resume", *SMALL], rf"steps_adam\.last\.h5: /optimizer: \[adam\] load_state_dict: '{param_step}' holds 1000000, more "
     r"than 'adam\.steps' \(\d+\)", "steps_adam.last.h5"),
    ("a step count the optimizer's disagrees with, resumed", ["train", "cleaner", "--data", "good.h5", "--out",
     "step_mismatch.h5", "--resume", *SMALL], r"step_mismatch\.last\.h5: the root attribute 'step' holds 7, but "
     r"/optimizer/adam\.steps holds 1: expected the same count", "step_mismatch.last.h5"),
    ("a negative epoch, resumed", ["train", "cleaner", "--data", "good.h5", "--out", "negative_epoch.h5", "--resume", *SMALL],
     r"negative_epoch\.last\.h5: the root attribute 'epoch' holds -5, expected a count >= 0", "negative_epoch.last.h5"),
    ("a generator state no generator has, resumed", ["train", "cleaner", "--data", "good.h5", "--out", "zero_rng.h5",
     "--resume", *SMALL], r"zero_rng\.last\.h5: /rng: the generator's four words are all 0", "zero_rng.last.h5"),
    ("a best loss that is not a number, resumed", ["train", "cleaner", "--data", "good.h5", "--out", "bad_best.h5",
     "--resume", *SMALL], r"bad_best\.last\.h5: config 'run\.best_val'", "bad_best.last.h5"),
    ("channels in another order, resumed", ["train", "cleaner", "--data", "reordered.h5", "--out", "reordered_run.h5",
     "--resume", *SMALL],
     rf"reordered_run\.last\.h5: the model's {C} channels are not reordered\.h5's {C} channels \(same names in the "
     rf"same order\): channel 1 is '{channels[0]}' in reordered_run\.last\.h5, '{channels[1]}' in reordered\.h5",
     "reordered_run.last.h5"),
    ("channels in another order, a GAN resumed", ["train", "inpaint", "--data", "reordered.h5", "--out",
     "reordered_gan.h5", "--resume", *GAN],
     rf"reordered_gan\.last\.h5: the model's {C} channels are not reordered\.h5's {C} channels \(same names in the "
     rf"same order\): channel 1 is '{channels[0]}'", "reordered_gan.last.h5"),
    ("channels in another order, a regressor resumed", ["train", "regressor", "--data", "reordered.h5", "--out",
     "regressor_reordered.h5", "--resume", "--epochs", "1", "--widths", "4,4,4", "--blocks", "1"],
     rf"regressor_reordered\.runs/[a-z_]+\.regressor\.last\.h5: the model's {C} channels are not reordered\.h5's {C} "
     rf"channels \(same names in the same order\): channel 1 is '{channels[0]}'", "regressor_reordered.h5"),
    ("NaN in the GAN's Adam state, resumed", ["train", "inpaint", "--data", "good.h5", "--out", "nan_gan.h5", "--resume",
     *GAN], rf"nan_gan\.last\.h5: /optimizer \(the entries 'gen\.\*'\): \[adam\] load_state_dict: "
     rf"'{gan_sq[len('gen.'):]}' holds nan at element 0", "nan_gan.last.h5"),
    ("channels in another order, evaluated", ["eval", "cleaner", "--model", "cleaner.h5", "--data", "reordered.h5",
     "--no-baselines", "--drift-minutes", "0"],
     rf"cleaner\.h5: the model's {C} channels are not reordered\.h5's {C} channels \(same names in the same order\): "
     rf"channel 1 is '{channels[0]}' in cleaner\.h5, '{channels[1]}' in reordered\.h5", None),
    ("time stamps 1e300 s apart, cleaned to CSV", ["clean", "--model", "cleaner.h5", "--in", "huge_time.csv", "--out",
     "o29.csv"], rf"clean: huge_time\.csv:3: the cleaned values are not finite: -?inf at frame 1, channel 0 "
     rf"\({channels[0]}\)", "o29.csv"),
    ("time stamps 1e300 s apart, cleaned to a dataset", ["clean", "--model", "cleaner.h5", "--in", "huge_time.h5", "--out",
     "o30.h5"], r"o30\.h5 \(being written\): /sequences/\w+/clean: expected finite values, found -?nan at frame \d+, "
     r"channel \d+ \(\w+\)", "o30.h5"),
    # Sizes bounded by the memory available (MOGRAD_MAX_MEMORY lowers it, so that the rows
    # hold on any machine), before any work.
    ("a drift test longer than memory allows", ["eval", "cleaner", "--model", "cleaner.h5", "--data", "good.h5",
     "--no-baselines", "--drift-minutes", "1e12"],
     r"--drift-minutes must be <= \d+ on this machine \(1000000000000 would need [0-9.e+]+ GiB for the drift sequence", None),
    ("a drift test longer than MOGRAD_MAX_MEMORY", ["eval", "cleaner", "--model", "cleaner.h5", "--data", "good.h5",
     "--no-baselines", "--drift-minutes", "10"],
     r"--drift-minutes must be <= 4 on this machine \(10 would need 37\.4 MiB .*; 16 MiB are available "
     r"\(MOGRAD_MAX_MEMORY\)\)", None, {"MOGRAD_MAX_MEMORY": "16M"}),
    ("a network larger than memory allows", ["train", "cleaner", "--data", "good.h5", "--out", "o31.h5", "--hidden",
     "4096", "--layers", "4"], r"train cleaner: 4 x LSTM\(4096\) over \d+ inputs would need 12 GiB, .*give a "
     r"smaller --hidden or --layers", "o31.h5", {"MOGRAD_MAX_MEMORY": "1G"}),
    ("batches larger than memory allows", ["train", "cleaner", "--data", "good.h5", "--out", "o32.h5", "--window", "10",
     "--batch", "32"], r"--batch must be <= \d+ on this machine \(\d+ would need [0-9.]+ MiB for batches of \d+-frame "
     r"windows \(--window 10 s\)", "o32.h5", {"MOGRAD_MAX_MEMORY": "16M"}),
    ("GAN batches larger than memory allows", ["train", "inpaint", "--data", "good.h5", "--group", "", "--out", "o34.h5",
     "--frames", "200", "--batch", "16"], r"--batch must be <= \d+ on this machine \(16 would need [0-9.]+ MiB for "
     r"batches of 200-frame windows \(--frames 200\) through 2 x BiLSTM\(128\)", "o34.h5", {"MOGRAD_MAX_MEMORY": "64M"}),
    ("overlapping windows larger than memory allows", ["train", "regressor", "--data", "good.h5", "--out", "o35.h5",
     "--overlap", "0.95", "--widths", "4,4,4", "--blocks", "1"], r"train regressor: \d+ windows of 64 frames "
     r"\(--window 64, --overlap 0\.95\) .* would need [0-9.]+ MiB, .*give a smaller --overlap", "o35.h5",
     {"MOGRAD_MAX_MEMORY": "1M"}),
    ("U-Nets larger than memory allows", ["train", "regressor", "--data", "good.h5", "--out", "o41.h5", "--widths",
     "1024,2048,4096", "--blocks", "1"], r"train regressor: the U-Nets of --widths 1024,2048,4096 --blocks 1 \(.*\) would "
     r"need [0-9.]+ GiB, and on this machine 256 MiB are available \(MOGRAD_MAX_MEMORY\); the widest that fits with "
     r"--blocks 1 is --widths \d+,\d+,\d+$", "o41.h5", {"MOGRAD_MAX_MEMORY": "256M"}),
    ("a memory cap that is not a size", ["train", "cleaner", "--data", "good.h5", "--out", "o33.h5"],
     r"MOGRAD_MAX_MEMORY: expected a number of bytes > 0, optionally followed by K, M or G, got 'lots'", "o33.h5",
     {"MOGRAD_MAX_MEMORY": "lots"}),
    ("a negative frame rate to import at", ["import", "--csv", "good.csv", "--out", "o36.h5", "--fps", "-30"],
     r"--fps: expected a number > 0, got '-30'", "o36.h5"),
    ("an edit by NaN", ["edit", "--model", "regressor.h5", "--in", "good.csv", "--controls", "mouth_corners*nan@40:120",
                        "--out", "o37.csv"], r"edit 'mouth_corners\*nan@40:120' at column 15: expected a finite number",
     "o37.csv"),
    ("a window of under 2 frames", ["train", "cleaner", "--data", "good.h5", "--out", "o38.h5", "--window", "0.01"],
     r"train cleaner: sequence \w+ at \d+ fps: a 0\.01 s window \(--window\) holds 0\.\d+ frames, expected at "
     r"least 2", "o38.h5"),
    ("a window of 1e300 s", ["train", "cleaner", "--data", "good.h5", "--out", "o39.h5", "--window", "1e300"],
     r"train cleaner: every sequence is shorter than a 1e\+300 s window", "o39.h5"),
    ("a time budget of 0 minutes (once: no limit)", ["train", "cleaner", "--data", "good.h5", "--out", "o40.h5",
     "--minutes", "0"], r"--minutes: expected a number > 0, got '0'", "o40.h5"),
    ("ragged CSV", ["import", "--csv", "ragged.csv", "--out", "o16.h5"], r"ragged\.csv:4: expected 63 cells", "o16.h5"),
    ("ragged CSV, cleaning", ["clean", "--model", "cleaner.h5", "--in", "ragged.csv", "--out", "o17.csv"],
     r"ragged\.csv:4: expected 63 cells", "o17.csv"),
    ("non-numeric cell", ["import", "--csv", "nonnumeric.csv", "--out", "o18.h5"],
     rf"nonnumeric\.csv:5: column {jaw + 1} \(JawOpen\): expected a number, found 'abc'", "o18.h5"),
    ("NaN cell", ["clean", "--model", "cleaner.h5", "--in", "nan.csv", "--out", "o19.csv"],
     rf"nan\.csv:5: column {jaw + 1} \(JawOpen\): expected a finite number", "o19.csv"),
    ("time stamps going backwards", ["import", "--csv", "backwards.csv", "--out", "o20.h5"],
     r"backwards\.csv:6: column 1 \(Timecode\): .*(backwards|increas|before)", "o20.h5"),
    ("time stamps going backwards, cleaning", ["clean", "--model", "cleaner.h5", "--in", "backwards.csv", "--out", "o21.csv"],
     r"backwards\.csv:6: column 1 \(Timecode\)", "o21.csv"),
    ("bad timecode", ["import", "--csv", "bad_timecode.csv", "--out", "o22.h5"],
     r"bad_timecode\.csv:3: column 1 \(Timecode\): expected a timecode", "o22.h5"),
    ("wrong BlendshapeCount", ["import", "--csv", "bad_count.csv", "--out", "o23.h5"],
     r"bad_count\.csv:3: column 2 \(BlendshapeCount\)", "o23.h5"),
    ("a channel the model needs is missing", ["clean", "--model", "cleaner.h5", "--in", "no_jaw.csv", "--out", "o24.csv"],
     r"no_jaw\.csv.*jawOpen", "o24.csv"),
    ("binary CSV", ["import", "--csv", "binary.csv", "--out", "o25.h5"], r"binary\.csv:2: contains a NUL byte", "o25.h5"),
    ("output in a missing directory (import)", ["import", "--csv", "good.csv", "--out", "nodir/o.h5"], r"nodir/o\.h5: the directory nodir does not exist", "nodir/o.h5"),
    ("output in a missing directory (clean)", ["clean", "--model", "cleaner.h5", "--in", "good.csv", "--out", "nodir/o.csv"],
     r"nodir/o\.csv: the directory nodir does not exist", "nodir/o.csv"),
    ("output in a missing directory (export)", ["export", "--in", "good.h5", "--seq", seq, "--out", "nodir/o.csv"],
     r"nodir/o\.csv: the directory nodir does not exist", "nodir/o.csv"),
    ("output in a missing directory (train)", ["train", "cleaner", "--data", "good.h5", "--out", "nodir/c.h5"],
     r"nodir/c\.h5: the directory nodir does not exist", "nodir/c.h5"),
    ("output in a missing directory (synth)", ["synth", "--preset", "demo", "--out", "nodir/s.h5"], r"nodir/s\.h5: the directory nodir does not exist", "nodir/s.h5"),
    ("output in a missing directory (plot)", ["plot", "good.h5", "--seq", seq, "--channels", "jawOpen", "--out", "nodir/p.svg"],
     r"--out: nodir/p\.svg: the directory nodir does not exist", "nodir/p.svg"),
    ("figure in a missing directory (inpaint --plot)", ["inpaint", "--model", "cleaner.h5", "--in", "good.h5", "--seq", seq,
     "--mask", "1:2", "--out", "o26.h5", "--plot", "nodir/f.svg"], r"--plot: nodir/f\.svg: the directory nodir does not exist", "o26.h5"),
    ("an existing output is kept (CSV)", ["clean", "--model", "cleaner.h5", "--in", "ragged.csv", "--out", "kept.csv"],
     r"ragged\.csv:4", "kept.csv"),
    ("an existing output is kept (dataset)", ["import", "--csv", "nonnumeric.csv", "--out", "kept.h5"],
     r"nonnumeric\.csv:5", "kept.h5"),
]


def snapshot(path):
    return open(path, "rb").read() if path and os.path.isfile(path) else None


failures = []
for name, args, pattern, out, *env in CASES:
    before = snapshot(out)
    try:
        r = run(*args, env=env[0] if env else None)
    except subprocess.TimeoutExpired:
        failures.append(f"{name}: no answer within {TIMEOUT} s (a hang)")
        continue
    problems = []
    # Notes (import's skipped columns) and CLI11's hint are not errors.
    errors = [l for l in r.stderr.splitlines() if l.strip() and not l.startswith(("mograd: note:", "Run with --help"))]
    if r.returncode < 0:
        problems.append(f"killed by signal {-r.returncode} (a crash)")
    elif r.returncode == 0:
        problems.append("exit code 0")
    if len(errors) != 1:
        problems.append(f"{len(errors)} lines on stderr, expected one error")
    if not re.search(pattern, r.stderr):
        problems.append(f"stderr does not match {pattern!r}")
    if out:
        if before is None and os.path.exists(out):
            problems.append(f"left an output {out}")
        if before is not None and snapshot(out) != before:
            problems.append(f"changed the existing {out}")
        d = os.path.dirname(out) or "."
        if os.path.isdir(d) and any(f.startswith(os.path.basename(out) + ".tmp") for f in os.listdir(d)):
            problems.append(f"left a temporary file beside {out}")
    line = errors[0] if errors else "(nothing)"
    print(f"{'ok  ' if not problems else 'FAIL'} {name:45s} exit {r.returncode:3d}  {line}")
    if problems:
        failures.append(f"{name}: {'; '.join(problems)}\n    mograd {' '.join(args)}\n    stderr: {r.stderr.strip()}")

if failures:
    print("\n" + "\n".join(failures))
    sys.exit(1)
print(f"all {len(CASES)} malformed inputs rejected cleanly")
