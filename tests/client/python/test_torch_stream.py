"""mugl_client.torch: MotionStream under a DataLoader with 2 workers gives
every motion of its sequence exactly once (the workers' (seed, index) ranges
are disjoint), the same motions for the same base seed, and padded batches
with lengths. Skipped, with a message, when PyTorch is missing."""
from __future__ import annotations

import pytest

torch = pytest.importorskip(
    "torch", reason="PyTorch is not installed (Debian: python3-torch); "
    "mugl_client.torch is not tested")

import numpy as np  # noqa: E402

from mugl_client.torch import (MotionLoader, MotionStream,  # noqa: E402
                               collate_motions)

CLASSES = ["hugging", 9, "kicking"]


def stream(server, **kwargs):
    options = dict(classes=CLASSES, num_motions=37, base_seed=11,
                   motions_per_request=5)
    options.update(kwargs)
    return MotionStream(server.target, **options)


def by_key(samples):
    out = {}
    for s in samples:
        key = (s["seed"], s["index"])
        assert key not in out, f"motion {key} twice"
        out[key] = s
    return out


def unbatch(batches):
    for b in batches:
        for i in range(len(b["lengths"])):
            sample = {k: b[k][i] for k in ("joints", "trajectory")}
            sample.update({k: int(b[k][i]) for k in (
                "num_people", "class_id", "seed", "index")})
            sample["length"] = int(b["lengths"][i])
            yield sample


def test_the_request_sequence_and_worker_ranges(server):
    s = stream(server)
    assert s.num_requests() == 8
    assert s.request(0) == ("hugging", 11, 5)
    assert s.request(1) == (9, 12, 5)
    assert s.request(7) == (9, 18, 2)  # class 7 % 3; 37 = 7 * 5 + 2
    ranges = [list(s.requests_of_worker(w, 3)) for w in range(3)]
    assert sorted(sum(ranges, [])) == list(range(8))
    assert not set(ranges[0]) & set(ranges[1])
    with pytest.raises(ValueError, match="base_seed"):
        stream(server, base_seed=0)


def test_samples_are_padded_motions(server, client):
    samples = list(stream(server, num_motions=6, rotations=True))
    assert len(samples) == 6
    first = samples[0]
    (motion,) = client.generate("hugging", count=1, seed=11)
    assert first["joints"].shape == (64, 2, 24, 3)
    assert first["rotations"].shape == (64, 2, 24, 4)
    assert first["length"] == motion.num_frames
    assert first["class_id"] == motion.class_id
    frames = motion.num_frames
    np.testing.assert_allclose(first["joints"][:frames].numpy(),
                               motion.joints, atol=1e-5)
    assert not first["joints"][frames:].any()
    one_person = samples[5]  # request 1: class 9, one person
    assert one_person["class_id"] == 9 and one_person["num_people"] == 1
    assert not one_person["joints"][:, 1].any()


def test_two_workers_give_every_motion_once_reproducibly(server):
    alone = by_key(stream(server))
    assert len(alone) == 37
    loader = torch.utils.data.DataLoader(
        stream(server), batch_size=8, num_workers=2,
        collate_fn=collate_motions, timeout=60)
    together = by_key(unbatch(loader))
    assert together.keys() == alone.keys()
    for key, sample in together.items():
        expected = alone[key]
        assert sample["class_id"] == expected["class_id"]
        assert sample["length"] == expected["length"]
        frames = sample["length"]
        np.testing.assert_allclose(sample["joints"][:frames].numpy(),
                                   expected["joints"][:frames].numpy(),
                                   atol=1e-5)
    other = by_key(stream(server, base_seed=1000, num_motions=5))
    assert not other.keys() & alone.keys()


def test_collate_pads_to_the_longest_motion_with_lengths_and_mask(server):
    samples = list(stream(server, num_motions=10))
    batch = collate_motions(samples)
    lengths = [s["length"] for s in samples]
    longest = max(lengths)
    assert batch["joints"].shape == (10, longest, 2, 24, 3)
    assert batch["trajectory"].shape == (10, longest, 2, 3)
    assert batch["lengths"].tolist() == lengths
    assert batch["mask"].shape == (10, longest)
    assert batch["mask"].sum(1).tolist() == lengths
    assert not batch["joints"][~batch["mask"]].any()
    assert batch["class_id"].dtype == torch.int64
    untrimmed = collate_motions(samples, trim=False)
    assert untrimmed["joints"].shape[1] == 64


def test_motion_loader_gives_collate_motions_batches(server):
    plain = torch.utils.data.DataLoader(
        stream(server, rotations=True), batch_size=8, num_workers=2,
        collate_fn=collate_motions, timeout=60)
    packed = MotionLoader(stream(server, rotations=True), batch_size=8,
                          num_workers=2, timeout=60)
    count = 0
    for a, b in zip(plain, packed):
        assert a.keys() == b.keys()
        for key in a:
            assert a[key].dtype == b[key].dtype, key
            assert a[key].shape == b[key].shape, key
            # The two loaders' requests reach the server at once and are
            # batched with each other in whatever way they arrive; the
            # server's motions are the same bytes whatever their batch
            # (issue 17), so every tensor is exactly equal.
            assert torch.equal(a[key], b[key]), key
        count += len(a["lengths"])
    assert count == 37
