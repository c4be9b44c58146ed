"""Models and versions through the Python client, against a real mugl-server
started with --checkpoint (served as model "mugl", version 1): list_models(),
pinning a version with model= / model_version= on every model call, Motion
.model / .version, and NotFoundError for what the server does not serve."""
from __future__ import annotations

import asyncio

import pytest

import mugl_client
from mugl_client import _request


def test_selectors_become_request_fields():
    assert _request.selector(None, None) == ("", "")
    assert _request.selector("mugl", 3) == ("mugl", "3")
    assert _request.selector("", "canary") == ("", "canary")
    request = _request.generate_request(0, model="mugl", model_version="2")
    assert (request.model, request.model_version) == ("mugl", "2")
    assert _request.generate_request(0).model_version == ""
    with pytest.raises(TypeError):
        _request.selector("mugl", True)
    with pytest.raises(TypeError):
        _request.selector(7, None)


def test_list_models_shows_the_checkpoint_as_mugl_version_1(client):
    models = client.list_models()
    assert isinstance(models, mugl_client.ModelList)
    assert models.default_model == "mugl"
    mugl = models.model("mugl")
    assert mugl is not None
    assert mugl.default_version == 1
    assert [v.version for v in mugl.versions] == [1]
    version = mugl.version(1)
    assert version.state == "AVAILABLE" and version.available
    assert version.error == ""
    assert version.model_version == "mugl-official-199"
    assert len(version.content_sha256) == 64
    assert models.model("no-such-model") is None


def test_pinned_generate_gets_that_version(client):
    motions = list(client.generate("hugging", count=2, seed=7, model="mugl",
                                   model_version=1))
    assert [(m.model, m.version) for m in motions] == [("mugl", 1)] * 2
    unpinned = list(client.generate("hugging", count=2, seed=7))
    assert [(m.model, m.version) for m in unpinned] == [("mugl", 1)] * 2
    # The same version: the same motions.
    assert all((a.joints == b.joints).all()
               for a, b in zip(motions, unpinned))


def test_model_info_and_actions_take_the_selectors(client):
    info = client.model_info(model="mugl", model_version="1")
    assert (info.model, info.version) == ("mugl", 1)
    assert info.model_version == "mugl-official-199"
    assert client.model_info().version == 1
    assert len(client.actions(model="mugl", model_version=1)) == 120


def test_version_99_is_not_found(client):
    with pytest.raises(mugl_client.NotFoundError):
        list(client.generate(0, count=1, seed=1, model_version=99))
    with pytest.raises(mugl_client.NotFoundError):
        client.model_info(model_version=99)
    with pytest.raises(mugl_client.NotFoundError):
        client.actions(model="mugl", model_version="99")


def test_unknown_model_is_not_found_and_names_what_is_served(client):
    with pytest.raises(mugl_client.NotFoundError) as raised:
        list(client.generate(0, count=1, seed=1, model="no-such-model"))
    assert "mugl" in str(raised.value)
    with pytest.raises(mugl_client.NotFoundError):
        client.model_info(model="no-such-model")


def test_async_client_takes_the_same_selectors(server):
    async def run():
        async with mugl_client.AsyncClient(server.target,
                                           timeout_s=60) as client:
            models = await client.list_models()
            assert models.model("mugl").version(1).state == "AVAILABLE"
            motions = [m async for m in client.generate(
                0, count=1, seed=3, model="mugl", model_version=1)]
            assert (motions[0].model, motions[0].version) == ("mugl", 1)
            info = await client.model_info(model="mugl", model_version=1)
            assert info.version == 1
            with pytest.raises(mugl_client.NotFoundError):
                [m async for m in client.generate(0, count=1, seed=3,
                                                  model_version=99)]
            with pytest.raises(mugl_client.NotFoundError):
                await client.actions(model="no-such-model")

    asyncio.run(run())


def test_motion_stream_pins_its_requests(server):
    pytest.importorskip("torch")
    from mugl_client.torch import MotionStream
    pinned = MotionStream(server.target, [0], num_motions=3,
                          motions_per_request=2, model="mugl",
                          model_version=1)
    assert [s["index"] for s in pinned] == [0, 1, 0]
    missing = MotionStream(server.target, [0], num_motions=1,
                           model_version=99, retries=0)
    with pytest.raises(mugl_client.NotFoundError):
        list(missing)
