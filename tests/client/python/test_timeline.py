"""Client.timeline / AsyncClient.timeline against a real mugl-server on the
published weights: the parts concatenated (checked against a plain
GenerateTimeline stream), the segments' ranges, the durations, determinism,
sync against async, the typed errors naming the segment, and the writers
with the server's file names (timeline_seed<seed>)."""
from __future__ import annotations

import asyncio
import json

import grpc
import numpy as np
import pytest

import mugl_client
from mugl_client import _request
from mugl_client._proto import motion_pb2, motion_pb2_grpc

# 4 + 3 + own length + 2.5 s upsampled: well over one part of 256 frames.
SEGMENTS = [("walking towards", 4), {"class": "shaking hands", "seconds": 3},
            "hugging", {"class": 9, "seconds": 2.5}]
NAMES = ["walking towards", "shaking hands", "hugging", "clapping"]


def run(coroutine):
    return asyncio.run(asyncio.wait_for(coroutine, timeout=120))


@pytest.fixture(scope="module")
def upsampled(client):
    return client.timeline(SEGMENTS, seed=7, upsample=True)


def assert_same_timeline(a, b):
    assert a.segments == b.segments
    assert a.fps == b.fps and a.num_frames == b.num_frames
    for name in ("joints", "trajectory", "rotations"):
        x, y = getattr(a.motion, name), getattr(b.motion, name)
        assert (x is None) == (y is None), name
        if x is not None:
            assert x.dtype == np.float32 and x.shape == y.shape, name
            np.testing.assert_array_equal(x, y, err_msg=name)


def test_timeline_is_one_motion_with_its_segments(upsampled):
    t = upsampled
    assert isinstance(t, mugl_client.Timeline)
    m = t.motion
    assert isinstance(m, mugl_client.Motion)
    assert t.fps == pytest.approx(30.0) and m.upsampled
    assert t.seed == 7 and m.frame == "camera"
    assert m.num_people == 2  # two-person classes among the segments
    frames = m.num_frames
    assert frames > 256
    assert m.joints.shape == (frames, 2, 24, 3)
    assert m.trajectory.shape == (frames, 2, 3)
    assert m.rotations.shape == (frames, 2, 24, 4)  # rotations by default
    for array in (m.joints, m.trajectory, m.rotations):
        assert array.flags.c_contiguous and np.all(np.isfinite(array))
    np.testing.assert_allclose(np.linalg.norm(m.rotations, axis=-1), 1,
                               atol=1e-4)
    assert [s.class_name for s in t.segments] == NAMES
    assert all(isinstance(s, mugl_client.TimelineSegment)
               for s in t.segments)
    assert t.duration_s == pytest.approx(frames / 30.0)


def test_parts_concatenate_to_total_frames(server, upsampled):
    request = _request.timeline_request(SEGMENTS, seed=7, upsample=True)
    with grpc.insecure_channel(server.target) as channel:
        stub = motion_pb2_grpc.MotionGeneratorStub(channel)
        parts = list(stub.GenerateTimeline(request, timeout=60))
    assert len(parts) >= 2
    total = parts[0].total_frames
    assert total == upsampled.num_frames
    assert [p.first_frame for p in parts] == list(
        range(0, total, 256))
    assert all(p.motion.num_frames <= 256 for p in parts)
    assert sum(p.motion.num_frames for p in parts) == total
    assert len(parts[0].segments) == len(SEGMENTS)
    assert all(not p.segments for p in parts[1:])
    joints = np.concatenate([np.array(p.motion.joints, dtype=np.float32)
                             for p in parts])
    np.testing.assert_array_equal(joints.reshape(upsampled.motion.joints.shape),
                                  upsampled.motion.joints)


@pytest.mark.parametrize("upsample", [False, True])
def test_segment_ranges_cover_every_frame(client, upsampled, upsample):
    t = upsampled if upsample else client.timeline(SEGMENTS, seed=7)
    first = 0
    for s in t.segments:
        assert s.first_frame == first and s.num_frames >= 1
        first = s.end_frame
    assert first == t.num_frames
    owner = [t.segment_at(f).class_name for f in range(t.num_frames)]
    assert owner[0] == NAMES[0] and owner[-1] == NAMES[-1]
    assert sorted(set(owner), key=owner.index) == NAMES
    with pytest.raises(IndexError):
        t.segment_at(t.num_frames)


@pytest.mark.parametrize("upsample", [False, True])
def test_durations_within_one_frame(client, upsample):
    segments = [("clapping", 2.0), ("hand waving", 3.3),
                {"class": "shake head", "frames": 11}, ("nod head_bow", 1.0)]
    t = client.timeline(segments, seed=3, upsample=upsample)
    fps = 30.0 if upsample else 7.5
    assert t.fps == pytest.approx(fps)
    assert t.motion.num_people == 1
    got = [s.num_frames for s in t.segments]
    assert abs(got[0] - 2.0 * fps) <= 1
    assert abs(got[1] - 3.3 * fps) <= 1
    assert got[2] == 11
    assert abs(got[3] - 1.0 * fps) <= 1
    assert abs(t.duration_s - (2.0 + 3.3 + 11 / fps + 1.0)) <= 4 / fps


def test_the_same_request_twice_gives_identical_arrays(client, upsampled):
    again = client.timeline(SEGMENTS, seed=7, upsample=True)
    assert_same_timeline(again, upsampled)
    other = client.timeline(SEGMENTS, seed=8, upsample=True)
    assert not np.array_equal(other.motion.joints[:10],
                              upsampled.motion.joints[:10])


def test_sync_and_async_give_the_same_motion(server, client, upsampled):
    async def calls():
        async with mugl_client.AsyncClient(server.target,
                                           timeout_s=60) as aclient:
            return await aclient.timeline(SEGMENTS, seed=7, upsample=True)

    assert_same_timeline(run(calls()), upsampled)


def test_options(client):
    segments = [("hugging", 2)]
    t = client.timeline(segments, seed=5, rotations=False,
                        frame="y_up_centered", viewpoint=1)
    assert t.motion.rotations is None and t.motion.frame == "y_up_centered"
    assert t.motion.viewpoint == 1
    np.testing.assert_allclose(t.motion.joints[0, 0, 0], 0, atol=1e-5)
    picked = client.timeline(segments)  # seed 0: the server picks one
    assert picked.seed != 0
    assert_same_timeline(client.timeline(segments, seed=picked.seed),
                         picked)
    assert client.timeline([15], seed=5, model="mugl",
                           model_version=1).motion.version == 1


def test_bad_segments_raise_with_the_segment_named(client):
    with pytest.raises(mugl_client.InvalidArgumentError,
                       match=r"segments\[1\]\.class_name: unknown class "
                             r"\"huging\"") as raised:
        client.timeline(["clapping", ("huging", 2)])
    assert raised.value.code == grpc.StatusCode.INVALID_ARGUMENT
    with pytest.raises(mugl_client.InvalidArgumentError,
                       match=r"segments\[2\]"):
        client.timeline(["clapping", "hugging", ("clapping", -1)])
    with pytest.raises(mugl_client.InvalidArgumentError,
                       match=r"segments\[0\]"):
        client.timeline([{"class": 500, "seconds": 2}])
    with pytest.raises(mugl_client.InvalidArgumentError, match="segments"):
        client.timeline(["clapping"] * 17)
    with pytest.raises(mugl_client.InvalidArgumentError, match="segments"):
        client.timeline([])
    with pytest.raises(mugl_client.NotFoundError):
        client.timeline(["clapping"], model="nope")
    # Shapes the package refuses before sending, naming the segment too.
    with pytest.raises(ValueError, match=r"segments\[1\]: unknown key "
                                         r"'second'"):
        client.timeline(["clapping", {"class": "hugging", "second": 2}])
    with pytest.raises(ValueError, match=r"segments\[0\]: \"seconds\" and "
                                         r"\"frames\""):
        client.timeline([{"class": 9, "seconds": 2, "frames": 3}])
    with pytest.raises(ValueError, match=r"segments\[0\]: a \(class, "
                                         r"seconds\) pair"):
        client.timeline([("clapping", 2, 3)])
    with pytest.raises(ValueError, match=r"segments\[1\]\.seconds: 0 is "
                                         "not positive"):
        client.timeline(["clapping", ("hugging", 0)])
    with pytest.raises(TypeError, match=r"segments\[0\]\.class"):
        client.timeline([2.5])
    with pytest.raises(TypeError, match="segments: a list"):
        client.timeline("clapping")


def test_async_errors_name_the_segment(server):
    async def bad():
        async with mugl_client.AsyncClient(server.target) as aclient:
            return await aclient.timeline(["clapping", "hugging",
                                           ("drink water", -2)])

    with pytest.raises(mugl_client.InvalidArgumentError,
                       match=r"segments\[2\]"):
        run(bad())


def test_timeout_is_a_deadline(client):
    with pytest.raises(mugl_client.DeadlineExceededError):
        client.timeline([("walking towards", 60), ("hugging", 59)],
                        upsample=True, timeout=1e-4)


def test_writers_name_files_as_the_server_does(upsampled, model_info,
                                               tmp_path):
    t = upsampled
    assert t.file_stem() == "timeline_seed7"
    path = t.to_json(tmp_path, model_info)
    assert path == str(tmp_path / "timeline_seed7.json")
    doc = json.loads((tmp_path / "timeline_seed7.json").read_text())
    assert doc["schema"] == "mugl.motion.v1"
    assert doc["num_frames"] == t.num_frames and doc["num_people"] == 2
    np.testing.assert_allclose(np.array(doc["joints"]), t.motion.joints,
                               atol=1e-6)
    assert t.to_npz(tmp_path, model_info) == str(tmp_path /
                                                  "timeline_seed7.npz")
    with np.load(tmp_path / "timeline_seed7.npz") as npz:
        np.testing.assert_array_equal(npz["motion_0000_joints"],
                                      t.motion.joints)
        assert int(npz["num_frames"][0]) == t.num_frames
    smplx_dir = tmp_path / "smplx"
    smplx_dir.mkdir()
    written = t.write_smplx(smplx_dir, model_info)
    assert [p.rsplit("/", 1)[1] for p in written] == [
        "timeline_seed7_p1.npz", "timeline_seed7_p2.npz"]
    with np.load(written[0]) as p1:
        assert p1["poses"].shape == (t.num_frames, 165)
        assert float(p1["mocap_frame_rate"]) == pytest.approx(30.0)
    one = tmp_path / "one.json"
    assert t.to_json(one, model_info) == str(one)
