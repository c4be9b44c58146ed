"""Channel options shared by Client, AsyncClient and AdminClient: plaintext,
or TLS trusting the given PEM roots. Pure functions; thread-safe."""
from __future__ import annotations

import os

import grpc


def root_certificates(tls_root_certs) -> bytes | None:
    """PEM bytes from `tls_root_certs`: None (plaintext), the PEM itself
    (bytes) or the path of a PEM file (str or os.PathLike)."""
    if tls_root_certs is None:
        return None
    if isinstance(tls_root_certs, bytes):
        return tls_root_certs
    with open(os.fspath(tls_root_certs), "rb") as f:
        return f.read()


def credentials(tls_root_certs) -> grpc.ChannelCredentials | None:
    roots = root_certificates(tls_root_certs)
    if roots is None:
        return None
    return grpc.ssl_channel_credentials(root_certificates=roots)


def sync_channel(target: str, tls_root_certs) -> grpc.Channel:
    creds = credentials(tls_root_certs)
    if creds is None:
        return grpc.insecure_channel(target)
    return grpc.secure_channel(target, creds)


def aio_channel(target: str, tls_root_certs) -> grpc.aio.Channel:
    creds = credentials(tls_root_certs)
    if creds is None:
        return grpc.aio.insecure_channel(target)
    return grpc.aio.secure_channel(target, creds)
