#!/usr/bin/python3
"""The published MUGL trainer's optimisation step, timed on this machine.

Runs the release's own training loop, `train()` of its pose.py, unchanged:
its `Model` (model/model.py), its forward kinematics `fkt` and
`loss_function` (utils/util.py), torch.optim.Adam(lr 1.5e-2, weight decay
0.001) as its `__main__` builds them, on CPU. The batch (100 samples by
default) goes through the release's own `NTUDataset` and a DataLoader once,
so the trainer sees the tensors and element types its loader would give it;
the loop is then fed that same batch every step (data loading is not timed,
as bench/train_bench.cc's BM_TrainStepFast does not time it). A step's time
is the time from the loop receiving its batch to it asking for the next one:
forward, the four kinematics calls, the loss, backward, Adam and the loop's
own bookkeeping.

The data has our training files' shapes and element types
(docs/training.md): rot6d (B, 64, 288) float32 from random rotations, mask
(B, 64, 144) uint8 (person 1's valid frames, person 2's for two-person
classes), y one-hot (B, 120) uint8, root (B, 64, 2, 3) float32 (the loader
makes the (B, 64, 6) residual the model expects), seq (B, 64) float32 (the
length curve), mean_pose (B, 144) float32 (the release's skeleton.npy plus
noise).

    OMP_WAIT_POLICY=PASSIVE /usr/bin/python3 bench/train_peer_step.py
    bench/train_peer_step.py --profile     # per-stage times

Without OMP_WAIT_POLICY in the environment the script re-executes itself
with PASSIVE (mugl-train's and train_bench's default; libgomp reads it only
at start-up), and OPENBLAS_NUM_THREADS defaults to --threads.

The release imports h5py and matplotlib at module level (data loading,
plots). Neither is used by a training step; when one is not installed the
script puts an empty stand-in module in its place and says so in the JSON
("stubbed"). Prints one JSON object on stdout.
"""

import argparse
import json
import os
import sys
import time
import types

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_CODE = os.path.join(HERE, "..", "..", "shared", "mugl-official",
                            "code")


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--code", default=os.environ.get("MUGL_OFFICIAL_CODE",
                                                    DEFAULT_CODE),
                   help="the release's code/ folder (default: %(default)s)")
    p.add_argument("--batch", type=int, default=100)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--warmup", type=int, default=1,
                   help="untimed steps first (default 1)")
    p.add_argument("--steps", type=int, default=3,
                   help="timed steps (default 3)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--profile", action="store_true",
                   help="also time each stage of the timed steps: encoder, "
                   "latent (mixture KL, linear layers), decoder, kinematics, "
                   "loss, backward, optimizer, other")
    return p.parse_args()


def reexec_with_env(threads):
    """libgomp and OpenBLAS read these at start-up only."""
    changed = False
    if "OMP_WAIT_POLICY" not in os.environ:
        os.environ["OMP_WAIT_POLICY"] = "PASSIVE"
        changed = True
    if "OPENBLAS_NUM_THREADS" not in os.environ:
        os.environ["OPENBLAS_NUM_THREADS"] = str(threads)
        changed = True
    if changed:
        os.execv(sys.executable, [sys.executable] + sys.argv)


def stub_missing(names):
    """Empty stand-ins for the plotting/HDF5 modules the release imports."""
    stubbed = []
    for name in names:
        try:
            __import__(name)
        except ImportError:
            stubbed.append(name)
            parts = name.split(".")
            for i in range(1, len(parts) + 1):
                sub = ".".join(parts[:i])
                if sub not in sys.modules:
                    sys.modules[sub] = types.ModuleType(sub)
                if i > 1:
                    setattr(sys.modules[".".join(parts[:i - 1])], parts[i - 1],
                            sys.modules[sub])
            if name == "mpl_toolkits.mplot3d":
                sys.modules[name].Axes3D = object
    return stubbed


def random_rotations(rng, n):
    """n uniformly random rotation matrices (unit quaternions)."""
    import numpy as np
    q = rng.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    r = np.stack([
        1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    ], axis=1).reshape(n, 3, 3)
    return r


def make_batch(np, rng, batch, skeleton, two_person_classes):
    """One batch with our training files' shapes and element types."""
    frames, joints = 64, 48
    rot = random_rotations(rng, batch * frames * joints)
    # rot6d_to_rotmat reads the 6 numbers as a row-major 3 x 2 matrix: the
    # rotation's first two columns.
    rot6d = rot[:, :, :2].reshape(batch, frames, joints * 6).astype(np.float32)
    labels = rng.integers(0, 120, batch)
    y = np.zeros((batch, 120), np.uint8)
    y[np.arange(batch), labels] = 1
    lengths = rng.integers(20, 65, batch)
    mask = np.zeros((batch, frames, 144), np.uint8)
    seq = np.zeros((batch, frames), np.float32)
    t = np.arange(frames)
    for i in range(batch):
        mask[i, :lengths[i], :72] = 1
        if labels[i] in two_person_classes:
            mask[i, :lengths[i], 72:] = 1
        seq[i] = np.minimum((t + 1) / lengths[i], 1.0)
    steps = rng.standard_normal((batch, frames, 2, 3)) * 0.01
    root = (np.cumsum(steps, axis=1) +
            np.array([0.0, 0.0, 3.0])).astype(np.float32)
    root[:, :, 1, 0] += 0.8  # the second person beside the first
    mean_pose = (np.tile(skeleton.reshape(1, 72), (batch, 2)) +
                 rng.standard_normal((batch, 144)) * 0.01).astype(np.float32)
    return rot6d, mask, y, root, seq, mean_pose


class Timer:
    """Accumulates seconds per stage; wraps callables."""

    def __init__(self):
        self.on = False
        self.seconds = {}
        self.active = set()

    def wrap(self, stage, fn):
        def timed(*a, **k):
            if not self.on or stage in self.active:
                return fn(*a, **k)
            self.active.add(stage)
            start = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                self.seconds[stage] = (self.seconds.get(stage, 0.0) +
                                       time.perf_counter() - start)
                self.active.discard(stage)
        return timed


class Loader:
    """Hands the trainer's loop the same batch `steps` times and records
    when it asks for each one."""

    def __init__(self, batch, steps, n):
        self.batch, self.steps = batch, steps
        self.asked = []
        self.dataset = range(n)  # train() divides its sums by len(dataset)

    def __iter__(self):
        for _ in range(self.steps):
            self.asked.append(time.perf_counter())
            yield self.batch
        self.asked.append(time.perf_counter())


def main():
    args = parse_args()
    reexec_with_env(args.threads)
    code = os.path.abspath(args.code)
    if not os.path.isfile(os.path.join(code, "pose.py")):
        sys.stderr.write("train_peer_step: no pose.py in %s\n" % code)
        return 2
    saved = sys.stdout
    sys.stdout = sys.stderr  # the release's modules print; JSON goes last
    stubbed = stub_missing(["h5py", "matplotlib", "matplotlib.pyplot",
                            "mpl_toolkits", "mpl_toolkits.mplot3d"])
    import numpy as np
    import torch
    import torch.nn as nn
    import torch.optim as optim
    torch.set_num_threads(args.threads)

    # pose.py loads ./files/skeleton.npy at import: import it from its folder.
    sys.path.insert(0, code)
    cwd = os.getcwd()
    os.chdir(code)
    try:
        import pose
    finally:
        os.chdir(cwd)
    import utils.util as util
    pose.device = torch.device("cpu")  # train() reads the module global

    rng = np.random.default_rng(args.seed)
    two_person = set(range(49, 60)) | set(range(105, 120))
    arrays = make_batch(np, rng, args.batch, pose.skeleton, two_person)
    rot6d, mask, y, root, seq, mean_pose = arrays
    # As get_datasets() does: labels by argmax, then NTUDataset and a loader.
    dataset = util.NTUDataset(rot6d, mask, np.argmax(y, axis=1), root, seq,
                              mean_pose)
    batch = next(iter(torch.utils.data.DataLoader(
        dataset, batch_size=args.batch, shuffle=False, num_workers=0)))

    # As pose.py's __main__ builds them.
    torch.manual_seed(args.seed)
    model = pose.Model(pose.num_class, pose.latent_dim).to(pose.device)
    optimizer = optim.Adam(model.parameters(), lr=pose.learning_rate,
                           weight_decay=0.001)
    l1 = nn.L1Loss().to(pose.device)
    model.train()

    timer = Timer()
    if args.profile:
        for name in ("encoder_net", "seq_encoder", "root_traj_encoder"):
            setattr(model, name, timer.wrap("encoder", getattr(model, name)))
        for name in ("decoder_net", "root_traj", "seq_decoder"):
            setattr(model, name, timer.wrap("decoder", getattr(model, name)))
        model.forward = timer.wrap("forward", model.forward)
        pose.fkt = timer.wrap("kinematics", pose.fkt)
        pose.loss_function = timer.wrap("loss", pose.loss_function)
        optimizer.step = timer.wrap("optimizer", optimizer.step)
        backward = torch.Tensor.backward
        torch.Tensor.backward = timer.wrap("backward", backward)

    # The cyclic KL-weight schedule train() indexes per batch.
    weights = util.frange_cycle_linear(max(args.warmup + args.steps, 8))
    if args.warmup > 0:
        pose.train(0, model, Loader(batch, args.warmup, args.batch),
                   optimizer, l1, weights)
    timer.on = True
    loader = Loader(batch, args.steps, args.batch)
    total = pose.train(1, model, loader, optimizer, l1, weights)
    sys.stdout = saved
    times = [b - a for a, b in zip(loader.asked, loader.asked[1:])]
    ordered = sorted(times)
    median = ordered[len(ordered) // 2] if len(ordered) % 2 else (
        (ordered[len(ordered) // 2 - 1] + ordered[len(ordered) // 2]) / 2)
    out = {
        "trainer": "published pose.py train()",
        "code": code,
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY"),
        "openblas_num_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        "batch": args.batch,
        "warmup_steps": args.warmup,
        "step_ms": [round(t * 1e3, 1) for t in times],
        "median_ms": round(median * 1e3, 1),
        "samples_per_s": round(args.batch / median, 2),
        "loss": float(total[0]),
        "stubbed": stubbed,
    }
    if args.profile:
        s = dict(timer.seconds)
        s["latent"] = (s.pop("forward", 0.0) - s.get("encoder", 0.0) -
                       s.get("decoder", 0.0))
        s["other"] = sum(times) - sum(s.values())
        order = ["encoder", "latent", "decoder", "kinematics", "loss",
                 "backward", "optimizer", "other"]
        out["profile_ms_per_step"] = {
            k: round(s.get(k, 0.0) * 1e3 / args.steps, 1) for k in order}
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
