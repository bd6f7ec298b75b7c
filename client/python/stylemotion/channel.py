"""Channels to a StyleMotion server: plaintext, or TLS (mutual with a client
certificate), with the PEM files checked as the C++ tools check them."""

import collections
import os
import stat

import grpc

MAX_PEM_BYTES = 1 << 20  # a certificate or key file


def read_pem(path, name, marker, kind):
    """A small PEM file's bytes, or ValueError naming `name` (the option)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as error:
        raise ValueError(f"{name}: cannot open {path}: {error.strerror}") from error
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise ValueError(f"{name}: {path} is not a regular file")
        data = f.read(MAX_PEM_BYTES + 1)
    if len(data) > MAX_PEM_BYTES:
        raise ValueError(f"{name}: {path} is larger than {MAX_PEM_BYTES} bytes")
    if marker.encode() not in data:
        raise ValueError(f"{name}: {path} holds no PEM {kind}")
    if (b"-----BEGIN ENCRYPTED PRIVATE KEY-----" in data or
            b"Proc-Type: 4,ENCRYPTED" in data):
        raise ValueError(f"{name}: {path} is encrypted; give it unencrypted")
    return data


class _Call(collections.namedtuple(
        "_Call", ("method", "timeout", "metadata", "credentials",
                  "wait_for_ready", "compression"))):
    """grpc.ClientCallDetails with the caller's fields replaced."""


def bearer_metadata(token, metadata):
    """`metadata` (a sequence or None) with "authorization: Bearer TOKEN"."""
    return list(metadata or []) + [("authorization", f"Bearer {token}")]


class BearerToken(grpc.UnaryUnaryClientInterceptor,
                  grpc.StreamStreamClientInterceptor):
    """Sends a server's --auth_tokens_file token on every call, as metadata
    (gRPC refuses call credentials on plaintext channels)."""

    def __init__(self, token):
        self._token = token

    def _details(self, details):
        return _Call(details.method, details.timeout,
                     bearer_metadata(self._token, details.metadata),
                     details.credentials,
                     getattr(details, "wait_for_ready", None),
                     getattr(details, "compression", None))

    def intercept_unary_unary(self, continuation, details, request):
        return continuation(self._details(details), request)

    def intercept_stream_stream(self, continuation, details, requests):
        return continuation(self._details(details), requests)


def connect(server, tls=False, ca_file="", cert_file="", key_file="",
            server_name="", token=""):
    """Plaintext, or TLS when any TLS argument is given; with `token`, every
    call carries it as a bearer token. ValueError names the argument that is
    wrong."""
    channel = _channel(server, tls, ca_file, cert_file, key_file, server_name)
    return grpc.intercept_channel(channel, BearerToken(token)) if token \
        else channel


def _channel(server, tls, ca_file, cert_file, key_file, server_name):
    if not (tls or ca_file or cert_file or key_file or server_name):
        return grpc.insecure_channel(server)
    if bool(cert_file) != bool(key_file):
        raise ValueError("--tls_cert_file and --tls_key_file go together")
    certificate = "-----BEGIN CERTIFICATE-----"
    credentials = grpc.ssl_channel_credentials(
        root_certificates=(read_pem(ca_file, "--tls_ca_file", certificate,
                                    "CA certificate") if ca_file else None),
        private_key=(read_pem(key_file, "--tls_key_file", "PRIVATE KEY-----",
                              "private key") if key_file else None),
        certificate_chain=(read_pem(cert_file, "--tls_cert_file", certificate,
                                    "certificate") if cert_file else None))
    options = []
    if server_name:
        options.append(("grpc.ssl_target_name_override", server_name))
    return grpc.secure_channel(server, credentials, options=options)
