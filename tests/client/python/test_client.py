"""Client against a real mugl-server on the published weights: every method,
the arrays' shapes and meaning, reproducibility, and the typed errors."""
from __future__ import annotations

import socket
import time

import numpy as np
import pytest

import mugl_client
from mugl_client import _retry


def test_actions_lists_every_class_in_id_order(client):
    actions = client.actions()
    assert len(actions) == 120
    assert [a.id for a in actions] == list(range(120))
    assert actions[0].name == "drink water"
    hugging = [a for a in actions if a.name == "hugging"]
    assert len(hugging) == 1 and hugging[0].num_people == 2
    assert all(a.num_people in (1, 2) for a in actions)


def test_model_info_describes_the_published_model(client):
    info = client.model_info()
    assert info.model_version == "mugl-official-199"
    assert len(info.content_sha256) == 64
    assert info.provenance.kind == "imported"
    assert info.sizes.num_classes == 120 and info.sizes.num_joints == 24
    assert info.fps == pytest.approx(7.5)
    assert info.num_viewpoints == 3
    assert info.joint_names[:3] == ("pelvis", "left_hip", "right_hip")
    assert info.parents.dtype == np.int32 and info.parents[0] == -1
    assert all(0 <= p < j for j, p in enumerate(info.parents) if j > 0)
    assert info.rest_pose.shape == (24, 3)
    assert info.rest_pose.dtype == np.float32
    assert [a.name for a in info.actions] == [a.name for a in client.actions()]


def test_generate_yields_motions_with_numpy_arrays(client):
    motions = list(client.generate("hugging", count=3, seed=7,
                                   rotations=True))
    assert [m.index for m in motions] == [0, 1, 2]
    for m in motions:
        assert isinstance(m, mugl_client.Motion)
        assert m.class_name == "hugging" and m.num_people == 2
        assert m.seed == 7 and m.frame == "camera" and m.viewpoint == 0
        assert m.model_version == "mugl-official-199"
        assert m.fps == pytest.approx(7.5) and not m.upsampled
        frames = m.num_frames
        assert 1 <= frames <= 64
        assert m.joints.shape == (frames, 2, 24, 3)
        assert m.trajectory.shape == (frames, 2, 3)
        assert m.rotations.shape == (frames, 2, 24, 4)
        for array in (m.joints, m.trajectory, m.rotations):
            assert array.dtype == np.float32 and array.flags.writeable
            assert array.flags.c_contiguous and np.all(np.isfinite(array))
        # Unit quaternions; people stand about 2.8 m from the camera.
        np.testing.assert_allclose(np.linalg.norm(m.rotations, axis=-1), 1,
                                   atol=1e-4)
        assert 1.0 < float(np.median(m.joints[..., 2])) < 6.0


def test_rotations_only_when_asked(client):
    (motion,) = client.generate(0, count=1, seed=3)
    assert motion.rotations is None
    assert motion.num_people == 1 and motion.class_name == "drink water"


def test_action_by_id_or_name_is_the_same_class(client):
    by_name = list(client.generate("  Hugging ", count=2, seed=5))
    class_id = by_name[0].class_id
    by_id = list(client.generate(class_id, count=2, seed=5))
    for a, b in zip(by_name, by_id):
        assert a.class_id == b.class_id
        np.testing.assert_allclose(a.joints, b.joints, atol=1e-5)


def test_the_same_request_returns_the_same_arrays(client):
    first = list(client.generate("kicking", count=4, seed=123,
                                 rotations=True))
    again = list(client.generate("kicking", count=4, seed=123,
                                 rotations=True))
    for a, b in zip(first, again):
        assert a.num_frames == b.num_frames
        np.testing.assert_allclose(a.joints, b.joints, atol=1e-5)
        np.testing.assert_allclose(a.trajectory, b.trajectory, atol=1e-5)
        np.testing.assert_allclose(a.rotations, b.rotations, atol=1e-5)
    other = list(client.generate("kicking", count=1, seed=124))
    assert not (other[0].num_frames == first[0].num_frames and np.allclose(
        other[0].joints, first[0].joints, atol=1e-3))


def test_a_longer_request_starts_with_the_shorter_ones_motions(client):
    short = list(client.generate(9, count=2, seed=77))
    long = list(client.generate(9, count=5, seed=77))
    assert len(long) == 5
    for a, b in zip(short, long):
        np.testing.assert_allclose(a.joints, b.joints, atol=1e-5)


def test_seed_zero_lets_the_server_pick_and_report_it(client):
    motions = list(client.generate(9, count=2, seed=0))
    assert motions[0].seed != 0 and motions[1].seed == motions[0].seed
    again = list(client.generate(9, count=1, seed=motions[0].seed))
    np.testing.assert_allclose(again[0].joints, motions[0].joints, atol=1e-5)


def test_options_frame_viewpoint_and_upsampling(client):
    (native,) = client.generate(9, count=1, seed=4, viewpoint=1)
    (yup,) = client.generate(9, count=1, seed=4, viewpoint=1,
                             frame="y_up_centered")
    (up,) = client.generate(9, count=1, seed=4, viewpoint=1, frame="y-up",
                            upsample=True)
    assert native.viewpoint == 1 and yup.frame == "y_up_centered"
    # Person 1's root starts at the origin of the y-up frame.
    np.testing.assert_allclose(yup.joints[0, 0, 0], 0, atol=1e-4)
    assert up.upsampled and up.fps == pytest.approx(30)
    assert up.num_frames == 4 * (native.num_frames - 1) + 1
    np.testing.assert_allclose(up.joints[::4], yup.joints, atol=1e-4)


def test_unknown_class_raises_invalid_argument_with_the_servers_message(
        client):
    with pytest.raises(mugl_client.InvalidArgumentError) as caught:
        list(client.generate("huging", count=1, seed=1))
    error = caught.value
    assert error.code.name == "INVALID_ARGUMENT"
    assert error.message.startswith('class_name: unknown class "huging"')
    assert '"hugging"' in error.message
    assert isinstance(error, mugl_client.MuglError)


def test_out_of_range_fields_name_the_field(client):
    with pytest.raises(mugl_client.InvalidArgumentError,
                       match=r"^INVALID_ARGUMENT: count: 0"):
        list(client.generate(1, count=0))
    with pytest.raises(mugl_client.InvalidArgumentError, match="class_id"):
        list(client.generate(500))
    with pytest.raises(mugl_client.InvalidArgumentError, match="viewpoint"):
        list(client.generate(1, viewpoint=7))
    with pytest.raises(ValueError, match="frame"):
        client.generate(1, frame="sideways")
    with pytest.raises(TypeError, match="action"):
        client.generate(1.5)


def test_deadline_exceeded_is_typed(client):
    with pytest.raises(mugl_client.DeadlineExceededError):
        with mugl_client.Client(client.target, timeout_s=1e-4) as hurried:
            list(hurried.generate(1, count=256, seed=1, upsample=True))


def test_closing_the_iterator_early_cancels_the_call(client):
    stream = client.generate(1, count=256, seed=9)
    first = next(stream)
    stream.close()
    assert first.index == 0
    assert len(list(client.generate(1, count=2, seed=9))) == 2


def closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_server_down_raises_unavailable_quickly():
    target = f"127.0.0.1:{closed_port()}"
    with mugl_client.Client(target) as down:
        start = time.monotonic()
        with pytest.raises(mugl_client.UnavailableError):
            down.actions()
        with pytest.raises(mugl_client.UnavailableError):
            list(down.generate("hugging"))
        assert time.monotonic() - start < 5


def test_retries_back_off_then_give_up_with_the_last_error():
    target = f"127.0.0.1:{closed_port()}"
    with mugl_client.Client(target, retries=3) as down:
        start = time.monotonic()
        with pytest.raises(mugl_client.UnavailableError):
            list(down.generate("hugging"))
        elapsed = time.monotonic() - start
    # Three waits of at least half of 0.1, 0.2 and 0.4 s, at most all of it.
    assert 0.35 <= elapsed < 5


def test_backoff_doubles_up_to_its_ceiling():
    for attempt in range(10):
        ceiling = min(2.0, 0.1 * 2 ** attempt)
        for _ in range(20):
            assert ceiling / 2 <= _retry.backoff_s(attempt) <= ceiling
