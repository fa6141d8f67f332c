# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""Client and AsyncClient: pocketing.v1.PocketingService over grpc / grpc.aio."""

from __future__ import annotations

import re
import warnings
from typing import Any, Iterator, List, Optional, Sequence, Tuple, Union

import grpc
from google.protobuf import json_format

from . import _rpc
from ._version import __version__
from .types import FieldViolation, Level, Passes, ServerInfo, event_from_pb
from .v1 import pocketing_pb2 as pb

SERVICE = "/pocketing.v1.PocketingService/"
GENERATE = SERVICE + "GenerateToolpath"
SERVER_INFO = SERVICE + "GetServerInfo"


class PocketingError(Exception):
    """A call that ended with a non-OK status.

    code: the grpc.StatusCode; code_name: its name ("INVALID_ARGUMENT", ...);
    message: the server's message; field_violations: every
    google.rpc.BadRequest field violation (FieldViolation(field, description));
    reason / metadata: the google.rpc.ErrorInfo (e.g. reason "QUEUE_FULL")."""

    def __init__(self, code: grpc.StatusCode, message: str,
                 field_violations: Sequence[FieldViolation] = (), reason: str = "",
                 metadata: Optional[dict] = None, details_undecodable: bool = False):
        self.code = code
        self.code_name = code.name if isinstance(code, grpc.StatusCode) else str(code)
        self.message = message
        self.field_violations: List[FieldViolation] = list(field_violations)
        self.reason = reason
        self.metadata = dict(metadata or {})
        self.details_undecodable = details_undecodable
        super().__init__(self._text())

    @property
    def fields(self) -> List[str]:
        """The field paths of every violation."""
        return [v.field for v in self.field_violations]

    def _text(self) -> str:
        text = f"{self.code_name}: {self.message or '(no message)'}"
        for v in self.field_violations:
            text += f"\n  {v.field or '(request)'}: {v.description}"
        if self.reason:
            text += f"\n  reason: {self.reason}"
            for k, val in sorted(self.metadata.items()):
                text += f" {k}={val}"
        if self.details_undecodable:
            text += "\n  (error details present but undecodable)"
        return text

    @classmethod
    def from_rpc_error(cls, error: grpc.RpcError) -> "PocketingError":
        code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
        message = error.details() if hasattr(error, "details") else str(error)
        trailing = error.trailing_metadata() if hasattr(error, "trailing_metadata") else None
        return cls.from_status(code, message or "", trailing or ())

    @classmethod
    def from_status(cls, code, message: str, trailing_metadata) -> "PocketingError":
        violations: List[FieldViolation] = []
        reason, meta, undecodable = "", {}, False
        for key, value in trailing_metadata:
            if key != _rpc.STATUS_DETAILS_KEY:
                continue
            try:
                status = _rpc.Status.FromString(value)
            except Exception:  # noqa: BLE001 - any parse failure is "undecodable"
                undecodable = True
                continue
            for detail in status.details:
                type_name = detail.type_url.rsplit("/", 1)[-1]
                try:
                    if type_name == "google.rpc.BadRequest":
                        bad = _rpc.BadRequest.FromString(detail.value)
                        violations += [FieldViolation(v.field, v.description) for v in bad.field_violations]
                    elif type_name == "google.rpc.ErrorInfo" and not reason:
                        info = _rpc.ErrorInfo.FromString(detail.value)
                        reason, meta = info.reason, dict(info.metadata)
                except Exception:  # noqa: BLE001
                    undecodable = True
        return cls(code, message, violations, reason, meta, undecodable)


class ServerVersionWarning(UserWarning):
    """The server is older than this package (its proto may lack fields this client sends)."""


def _version_tuple(v: str) -> Tuple[int, ...]:
    return tuple(int(x) for x in re.findall(r"\d+", v.split("+")[0].split("-")[0])[:3])


def check_server_version(server_version: str, stacklevel: int = 3) -> bool:
    """Warns (ServerVersionWarning) when server_version is older than this package's; True if ok."""
    ours, theirs = _version_tuple(__version__), _version_tuple(server_version)
    if not theirs or theirs < ours:
        warnings.warn(f"pocketd {server_version or '(no version)'} is older than the pocketing "
                      f"client {__version__} (its proto may not know every field this client "
                      "sends)", ServerVersionWarning, stacklevel=stacklevel)
        return False
    return True


def read_request(path_or_json: str) -> pb.GenerateToolpathRequest:
    """A GenerateToolpathRequest from a JSON file (the proto3 JSON mapping, as
    `pocket generate --input x.json` reads) or a JSON string."""
    text = path_or_json
    if not path_or_json.lstrip().startswith("{"):
        with open(path_or_json, encoding="utf-8") as f:
            text = f.read()
    return json_format.Parse(text, pb.GenerateToolpathRequest())


_SCHEMES = {"axis": pb.SCHEME_AXIS, "multi_stencil": pb.SCHEME_MULTI_STENCIL, "exact": pb.SCHEME_EXACT}


def to_pocket(pocket) -> pb.Pocket:
    """A pb.Pocket from a pb.Pocket, a dict (proto3 JSON mapping) or a shapely Polygon."""
    if isinstance(pocket, pb.Pocket):
        return pocket
    if isinstance(pocket, dict):
        return json_format.ParseDict(pocket, pb.Pocket())
    if hasattr(pocket, "exterior") and hasattr(pocket, "interiors"):
        from .convert import pocket_from_shapely

        return pocket_from_shapely(pocket)
    raise TypeError(f"pocket: expected pocketing.v1.Pocket, dict or shapely Polygon, got {type(pocket).__name__}")


def build_request(pocket=None, *, tool_radius: float = 0.0, stepover: float = 0.0,
                  grid_resolution: float = 0.0, scheme: Union[str, int, None] = None,
                  tolerance: float = 0.0, max_levels: int = 0, label: str = "",
                  boundary_sample_ratio: float = 0.0, machining: Union[None, dict, Any] = None,
                  request: Optional[pb.GenerateToolpathRequest] = None) -> pb.GenerateToolpathRequest:
    """A GenerateToolpathRequest. `request` (a GenerateToolpathRequest) is copied and
    the other arguments given override it. scheme: "exact", "axis", "multi_stencil"
    or a pb.Scheme value. machining: a pb.MachiningOptions, or a dict of its fields
    ({} plans with every default)."""
    out = pb.GenerateToolpathRequest()
    if request is not None:
        out.CopyFrom(request)
    if pocket is not None:
        out.pocket.CopyFrom(to_pocket(pocket))
    for name, value in (("tool_radius", tool_radius), ("stepover", stepover),
                        ("grid_resolution", grid_resolution), ("tolerance", tolerance),
                        ("max_levels", max_levels), ("label", label),
                        ("boundary_sample_ratio", boundary_sample_ratio)):
        if value:
            setattr(out, name, value)
    if scheme is not None:
        out.scheme = _SCHEMES[scheme.lower()] if isinstance(scheme, str) else int(scheme)
    if machining is not None:
        if isinstance(machining, dict):
            out.machining.CopyFrom(json_format.ParseDict(machining, pb.MachiningOptions()))
        else:
            out.machining.CopyFrom(machining)
    return out


def _credentials(tls) -> Optional[grpc.ChannelCredentials]:
    """tls: None/False plaintext; True the system roots; bytes/str a PEM root
    certificate; a grpc.ChannelCredentials as is."""
    if tls is None or tls is False:
        return None
    if tls is True:
        return grpc.ssl_channel_credentials()
    if isinstance(tls, grpc.ChannelCredentials):
        return tls
    if isinstance(tls, str):
        tls = tls.encode()
    if isinstance(tls, bytes):
        return grpc.ssl_channel_credentials(root_certificates=tls)
    raise TypeError("tls: None, True, PEM bytes or grpc.ChannelCredentials")


_DEFAULT_OPTIONS = [("grpc.max_receive_message_length", 256 * 1024 * 1024)]


class _Base:
    def __init__(self, address: str, *, timeout: Optional[float] = None, tls=None,
                 token: Optional[str] = None, options: Sequence[Tuple[str, Any]] = ()):
        self.address = address
        self.timeout = timeout
        self._credentials = _credentials(tls)
        self._metadata: Tuple[Tuple[str, str], ...] = (("authorization", f"Bearer {token}"),) if token else ()
        self._options = list(_DEFAULT_OPTIONS) + list(options)

    def _timeout(self, timeout):
        return self.timeout if timeout is _UNSET else timeout


_UNSET = object()


def _request_from(pocket, kwargs) -> pb.GenerateToolpathRequest:
    if isinstance(pocket, pb.GenerateToolpathRequest):
        return build_request(request=pocket, **kwargs)
    return build_request(pocket, **kwargs)


class ToolpathStream:
    """The events of one GenerateToolpath call, typed, as they arrive: one
    Accepted, the Level (and, with machining, Passes) events, one Summary.

    Iterate it (or `levels()` / `passes()`); `close()` (also on `with` exit, on
    garbage collection, and when a `levels()` generator is closed) cancels the
    call: the server stops the job. A failed call raises PocketingError from
    the iteration. `accepted` and `summary` hold those events once seen."""

    def __init__(self, call):
        self._call = call
        self._closed = False
        self.accepted = None
        self.summary = None

    def __iter__(self):
        return self

    def __next__(self):
        if self._closed:
            raise StopIteration
        while True:
            try:
                message = next(self._call)
            except StopIteration:
                self._closed = True
                raise
            except grpc.RpcError as e:
                self._closed = True
                if e.code() == grpc.StatusCode.CANCELLED and getattr(self, "_cancelled", False):
                    raise StopIteration from None
                raise PocketingError.from_rpc_error(e) from None
            event = event_from_pb(message)
            if event is None:
                continue
            kind = message.WhichOneof("event")
            if kind == "accepted":
                self.accepted = event
            elif kind == "summary":
                self.summary = event
            return event

    def levels(self) -> Iterator[Level]:
        """Only the Level events; closing this generator closes the stream."""
        try:
            for e in self:
                if isinstance(e, Level):
                    yield e
        finally:
            self.close()

    def passes(self) -> Iterator[Any]:
        """Only the Pass objects of the Passes events, in cut order."""
        try:
            for e in self:
                if isinstance(e, Passes):
                    yield from e.passes
        finally:
            self.close()

    def close(self):
        """Cancels the call if it is still running (a no-op after the summary)."""
        if not self._closed:
            self._closed = True
            self._cancelled = True
            self._call.cancel()

    cancel = close

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass


class Client(_Base):
    """A blocking client of pocketd.

    Client("127.0.0.1:50051", timeout=60) is a plaintext channel with a 60 s
    deadline per call (None: none). tls=True uses TLS with the system roots,
    tls=<PEM bytes> a root certificate, or pass grpc.ChannelCredentials; token
    sends `authorization: Bearer <token>` with every call (pocketd --auth-tokens
    checks it; without that flag pocketd ignores it). Client certificates
    (mutual TLS): pass grpc.ssl_channel_credentials(root, key, chain) as tls."""

    def __init__(self, address: str, *, timeout: Optional[float] = None, tls=None,
                 token: Optional[str] = None, options: Sequence[Tuple[str, Any]] = ()):
        super().__init__(address, timeout=timeout, tls=tls, token=token, options=options)
        if self._credentials is None:
            self._channel = grpc.insecure_channel(address, options=self._options)
        else:
            self._channel = grpc.secure_channel(address, self._credentials, options=self._options)
        self._generate = self._channel.unary_stream(
            GENERATE, request_serializer=pb.GenerateToolpathRequest.SerializeToString,
            response_deserializer=pb.GenerateToolpathResponse.FromString)
        self._info = self._channel.unary_unary(
            SERVER_INFO, request_serializer=pb.GetServerInfoRequest.SerializeToString,
            response_deserializer=pb.GetServerInfoResponse.FromString)
        self._health = self._channel.unary_unary(
            _rpc.HEALTH_CHECK, request_serializer=_rpc.HealthCheckRequest.SerializeToString,
            response_deserializer=_rpc.HealthCheckResponse.FromString)

    def generate(self, pocket, *, timeout=_UNSET, wait_for_ready: bool = False, **kwargs) -> ToolpathStream:
        """Starts a job and returns its ToolpathStream.

        pocket: a pb.GenerateToolpathRequest (the other arguments override its
        fields), or a pb.Pocket / dict / shapely Polygon with tool_radius=,
        stepover= and optionally grid_resolution, scheme, tolerance,
        max_levels, label, boundary_sample_ratio, machining (see
        build_request). timeout: this call's deadline in seconds (default: the
        client's)."""
        request = _request_from(pocket, kwargs)
        call = self._generate(request, timeout=self._timeout(timeout), metadata=self._metadata,
                              wait_for_ready=wait_for_ready)
        return ToolpathStream(call)

    def info(self, *, timeout=_UNSET, check_version: bool = True) -> ServerInfo:
        """The server's version, schemes and limits; warns (ServerVersionWarning)
        when the server is older than this package."""
        try:
            m = self._info(pb.GetServerInfoRequest(), timeout=self._timeout(timeout), metadata=self._metadata)
        except grpc.RpcError as e:
            raise PocketingError.from_rpc_error(e) from None
        if check_version:
            check_server_version(m.version)
        return ServerInfo.from_pb(m)

    def health(self, service: str = "", *, timeout=_UNSET) -> str:
        """grpc.health.v1 Check: "SERVING", "NOT_SERVING", ... (raises PocketingError
        when the call fails, e.g. UNAVAILABLE when nothing listens)."""
        try:
            m = self._health(_rpc.HealthCheckRequest(service=service), timeout=self._timeout(timeout),
                             metadata=self._metadata)
        except grpc.RpcError as e:
            raise PocketingError.from_rpc_error(e) from None
        return _rpc.SERVING_STATUS_NAMES.get(m.status, str(m.status))

    def close(self):
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class AsyncClient(_Base):
    """The grpc.aio twin of Client: `async for event in client.generate(...)`,
    `await client.info()`, `await client.health()`. Breaking out of the loop
    and closing the generator (`await gen.aclose()`, or leaving
    `async with contextlib.aclosing(...)`) cancels the call."""

    def __init__(self, address: str, *, timeout: Optional[float] = None, tls=None,
                 token: Optional[str] = None, options: Sequence[Tuple[str, Any]] = ()):
        super().__init__(address, timeout=timeout, tls=tls, token=token, options=options)
        from grpc import aio

        if self._credentials is None:
            self._channel = aio.insecure_channel(address, options=self._options)
        else:
            self._channel = aio.secure_channel(address, self._credentials, options=self._options)
        self._generate = self._channel.unary_stream(
            GENERATE, request_serializer=pb.GenerateToolpathRequest.SerializeToString,
            response_deserializer=pb.GenerateToolpathResponse.FromString)
        self._info = self._channel.unary_unary(
            SERVER_INFO, request_serializer=pb.GetServerInfoRequest.SerializeToString,
            response_deserializer=pb.GetServerInfoResponse.FromString)
        self._health = self._channel.unary_unary(
            _rpc.HEALTH_CHECK, request_serializer=_rpc.HealthCheckRequest.SerializeToString,
            response_deserializer=_rpc.HealthCheckResponse.FromString)

    async def generate(self, pocket, *, timeout=_UNSET, **kwargs):
        """An async generator of the typed events (see Client.generate)."""
        request = _request_from(pocket, kwargs)
        call = self._generate(request, timeout=self._timeout(timeout), metadata=self._metadata)
        try:
            while True:
                try:
                    message = await call.read()
                except grpc.RpcError as e:
                    raise PocketingError.from_rpc_error(e) from None
                if message is grpc.aio.EOF:
                    return
                event = event_from_pb(message)
                if event is not None:
                    yield event
        finally:
            if not call.done():
                call.cancel()

    async def info(self, *, timeout=_UNSET, check_version: bool = True) -> ServerInfo:
        try:
            m = await self._info(pb.GetServerInfoRequest(), timeout=self._timeout(timeout),
                                 metadata=self._metadata)
        except grpc.RpcError as e:
            raise PocketingError.from_rpc_error(e) from None
        if check_version:
            check_server_version(m.version)
        return ServerInfo.from_pb(m)

    async def health(self, service: str = "", *, timeout=_UNSET) -> str:
        try:
            m = await self._health(_rpc.HealthCheckRequest(service=service),
                                   timeout=self._timeout(timeout), metadata=self._metadata)
        except grpc.RpcError as e:
            raise PocketingError.from_rpc_error(e) from None
        return _rpc.SERVING_STATUS_NAMES.get(m.status, str(m.status))

    async def close(self):
        await self._channel.close()

    async def __aenter__(self):
        return self

    async def __aexit__(self, *exc):
        await self.close()
