"""AsyncClient (grpc.aio) and AdminClient (load-checkpoint with the bearer
token) against a real mugl-server started with an admin token."""
from __future__ import annotations

import asyncio

import numpy as np
import pytest

import mugl_client
from conftest import ADMIN_TOKEN


def run(coroutine):
    return asyncio.run(asyncio.wait_for(coroutine, timeout=60))


def test_async_client_matches_the_blocking_one(server, client):
    async def calls():
        async with mugl_client.AsyncClient(server.target,
                                           timeout_s=60) as aclient:
            actions = await aclient.actions()
            info = await aclient.model_info()
            motions = [m async for m in aclient.generate(
                "hugging", count=3, seed=8, rotations=True)]
            return actions, info, motions

    actions, info, motions = run(calls())
    assert actions == client.actions()
    assert info.model_version == "mugl-official-199"
    np.testing.assert_array_equal(info.rest_pose,
                                  client.model_info().rest_pose)
    expected = list(client.generate("hugging", count=3, seed=8,
                                    rotations=True))
    assert [m.index for m in motions] == [0, 1, 2]
    for a, b in zip(motions, expected):
        assert a.joints.shape == b.joints.shape
        np.testing.assert_allclose(a.joints, b.joints, atol=1e-5)
        np.testing.assert_allclose(a.rotations, b.rotations, atol=1e-5)


def test_async_errors_are_typed(server):
    async def unknown_class():
        async with mugl_client.AsyncClient(server.target) as aclient:
            return [m async for m in aclient.generate("huging")]

    with pytest.raises(mugl_client.InvalidArgumentError,
                       match='class_name: unknown class "huging"'):
        run(unknown_class())


def test_async_server_down_is_unavailable():
    async def down():
        async with mugl_client.AsyncClient("127.0.0.1:1",
                                           retries=1) as aclient:
            await aclient.actions()

    with pytest.raises(mugl_client.UnavailableError):
        run(down())


def test_admin_loads_a_checkpoint_with_the_token(server, checkpoint,
                                                 tmp_path):
    token_file = tmp_path / "token"
    token_file.write_text(f"  {ADMIN_TOKEN}\n")
    with mugl_client.AdminClient(server.admin_target, token_file=token_file,
                                 timeout_s=120) as admin:
        before = admin.model_info()
        info = admin.load_checkpoint(str(checkpoint.resolve()))
        assert info.model_version == "mugl-official-199"
        assert info.content_sha256 == before.content_sha256
        assert info.checkpoint_path == str(checkpoint.resolve())
        assert info.loaded_utc >= before.loaded_utc
        with pytest.raises(mugl_client.FailedPreconditionError):
            admin.load_checkpoint(str(tmp_path / "missing.mugl"))
        with pytest.raises(mugl_client.InvalidArgumentError, match="path"):
            admin.load_checkpoint("")


def test_admin_without_the_right_token_is_unauthenticated(server):
    for token in (None, "wrong-token"):
        with mugl_client.AdminClient(server.admin_target,
                                     token=token) as admin:
            with pytest.raises(mugl_client.UnauthenticatedError):
                admin.model_info()


def test_admin_token_arguments_are_checked(tmp_path):
    with pytest.raises(ValueError, match="not both"):
        mugl_client.AdminClient("127.0.0.1:1", token="a", token_file="b")
    (tmp_path / "empty").write_text("\n")
    with pytest.raises(ValueError, match="empty"):
        mugl_client.AdminClient("127.0.0.1:1", token_file=tmp_path / "empty")
