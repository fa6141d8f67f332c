# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""The few foreign messages the client reads: google.rpc.{Status, BadRequest,
ErrorInfo} (error details) and grpc.health.v1.{HealthCheckRequest,
HealthCheckResponse}.

They are built here from descriptors in a private pool instead of generated
google/rpc and grpc/health modules: those would land in the `google` and
`grpc` packages of the system and clash with googleapis-common-protos or
grpcio-health-checking when either is installed. Field numbers are those of
google/rpc/{status,error_details}.proto and grpc/health/v1/health.proto.
"""

from __future__ import annotations

from google.protobuf import any_pb2, descriptor_pb2, descriptor_pool

try:  # protobuf >= 4.22
    from google.protobuf.message_factory import GetMessageClass as _get_class
except ImportError:  # protobuf 4.21 (Debian bookworm)
    from google.protobuf import message_factory as _mf

    _factory = _mf.MessageFactory()

    def _get_class(descriptor):
        return _factory.GetPrototype(descriptor)

_F = descriptor_pb2.FieldDescriptorProto
_pool = descriptor_pool.DescriptorPool()
_pool.AddSerializedFile(any_pb2.DESCRIPTOR.serialized_pb)


def _field(msg, name, number, ftype, label=_F.LABEL_OPTIONAL, type_name=None):
    f = msg.field.add(name=name, number=number, type=ftype, label=label)
    if type_name:
        f.type_name = type_name
    return f


def _build():
    rpc = descriptor_pb2.FileDescriptorProto(
        name="pocketing_private/google_rpc.proto", package="google.rpc", syntax="proto3",
        dependency=["google/protobuf/any.proto"])
    status = rpc.message_type.add(name="Status")
    _field(status, "code", 1, _F.TYPE_INT32)
    _field(status, "message", 2, _F.TYPE_STRING)
    _field(status, "details", 3, _F.TYPE_MESSAGE, _F.LABEL_REPEATED, ".google.protobuf.Any")
    bad = rpc.message_type.add(name="BadRequest")
    violation = bad.nested_type.add(name="FieldViolation")
    _field(violation, "field", 1, _F.TYPE_STRING)
    _field(violation, "description", 2, _F.TYPE_STRING)
    _field(bad, "field_violations", 1, _F.TYPE_MESSAGE, _F.LABEL_REPEATED,
           ".google.rpc.BadRequest.FieldViolation")
    info = rpc.message_type.add(name="ErrorInfo")
    _field(info, "reason", 1, _F.TYPE_STRING)
    _field(info, "domain", 2, _F.TYPE_STRING)
    entry = info.nested_type.add(name="MetadataEntry")
    entry.options.map_entry = True
    _field(entry, "key", 1, _F.TYPE_STRING)
    _field(entry, "value", 2, _F.TYPE_STRING)
    _field(info, "metadata", 3, _F.TYPE_MESSAGE, _F.LABEL_REPEATED, ".google.rpc.ErrorInfo.MetadataEntry")
    _pool.Add(rpc)

    health = descriptor_pb2.FileDescriptorProto(
        name="pocketing_private/grpc_health.proto", package="grpc.health.v1", syntax="proto3")
    req = health.message_type.add(name="HealthCheckRequest")
    _field(req, "service", 1, _F.TYPE_STRING)
    resp = health.message_type.add(name="HealthCheckResponse")
    enum = resp.enum_type.add(name="ServingStatus")
    for number, name in enumerate(["UNKNOWN", "SERVING", "NOT_SERVING", "SERVICE_UNKNOWN"]):
        enum.value.add(name=name, number=number)
    _field(resp, "status", 1, _F.TYPE_ENUM, type_name=".grpc.health.v1.HealthCheckResponse.ServingStatus")
    _pool.Add(health)


_build()
Status = _get_class(_pool.FindMessageTypeByName("google.rpc.Status"))
BadRequest = _get_class(_pool.FindMessageTypeByName("google.rpc.BadRequest"))
ErrorInfo = _get_class(_pool.FindMessageTypeByName("google.rpc.ErrorInfo"))
HealthCheckRequest = _get_class(_pool.FindMessageTypeByName("grpc.health.v1.HealthCheckRequest"))
HealthCheckResponse = _get_class(_pool.FindMessageTypeByName("grpc.health.v1.HealthCheckResponse"))
SERVING_STATUS_NAMES = {0: "UNKNOWN", 1: "SERVING", 2: "NOT_SERVING", 3: "SERVICE_UNKNOWN"}

HEALTH_CHECK = "/grpc.health.v1.Health/Check"
STATUS_DETAILS_KEY = "grpc-status-details-bin"
