# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""pocketing: a Python client of pocketd (pocketing.v1.PocketingService).

    import pocketing
    client = pocketing.Client("127.0.0.1:50051", timeout=60)
    request = pocketing.read_request("examples/fig10_two_islands.json")
    for level in client.generate(request).levels():
        print(level.index, level.offset, len(level.contours))

docs/python.md has the whole API. The messages are pocketing.v1.pocketing_pb2
(generated from proto/ when the package is built).
"""

from ._version import __version__, PROTO_SHA256
from .client import (AsyncClient, Client, PocketingError, ServerVersionWarning, ToolpathStream,
                     build_request, check_server_version, read_request, to_pocket)
from .convert import pocket_from_shapely, pocket_to_shapely, pockets_from_ezdxf, pockets_from_shapely
from .types import Accepted, Contour, FieldViolation, Level, Pass, Passes, ServerInfo, Summary
from .v1 import pocketing_pb2

__all__ = [
    "__version__", "PROTO_SHA256", "AsyncClient", "Client", "PocketingError", "ServerVersionWarning",
    "ToolpathStream", "build_request", "check_server_version", "read_request", "to_pocket",
    "pocket_from_shapely", "pocket_to_shapely", "pockets_from_ezdxf", "pockets_from_shapely",
    "Accepted", "Contour", "FieldViolation", "Level", "Pass", "Passes", "ServerInfo", "Summary",
    "pocketing_pb2",
]
