"""Types and helpers shared by the reference foreign stages (ref_costd.py,
ref_plannerd.py), from docs/ipc.md §4.1-§4.4 and §4.8."""

import ctypes
import sys

import iceoryx2 as iox2
import numpy as np

from iceoryx2_client import GRID_PREFIX_FIELDS


class MapIncrementHeader(ctypes.Structure):
    """docs/ipc.md §4.1, 88 bytes."""
    _fields_ = GRID_PREFIX_FIELDS + [
        ("patch_i0", ctypes.c_uint32), ("patch_j0", ctypes.c_uint32),
        ("patch_w", ctypes.c_uint32), ("patch_h", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name():
        return "vctp.MapIncrementHeader.v1"


class MapCell(ctypes.Structure):
    """docs/ipc.md §4.2, 16 bytes."""
    _fields_ = [("z_support_m", ctypes.c_float), ("z_upper_m", ctypes.c_float),
                ("confidence", ctypes.c_float), ("surface", ctypes.c_uint8),
                ("flags", ctypes.c_uint8), ("reserved", ctypes.c_uint16)]

    @staticmethod
    def type_name():
        return "vctp.MapCell.v1"


class CostUpdateHeader(ctypes.Structure):
    """docs/ipc.md §4.3, 120 bytes."""
    _fields_ = GRID_PREFIX_FIELDS + [
        ("rect_i0", ctypes.c_uint32), ("rect_j0", ctypes.c_uint32),
        ("rect_w", ctypes.c_uint32), ("rect_h", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32), ("map_seq", ctypes.c_uint64),
        ("recomputed_pairs", ctypes.c_uint64), ("source_sent_ns", ctypes.c_uint64),
        ("compute_ns", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name():
        return "vctp.CostUpdateHeader.v1"


class CellCost(ctypes.Structure):
    """docs/ipc.md §4.4, 288 bytes: 8 HeadingCost of 36 bytes (only read via numpy)."""
    _fields_ = [("raw", ctypes.c_uint32 * 72)]

    @staticmethod
    def type_name():
        return "vctp.CellCost.v1"


class SnapshotRequest(ctypes.Structure):
    """docs/ipc.md §4.8, 24 bytes."""
    _fields_ = [("schema_version", ctypes.c_uint32), ("flags", ctypes.c_uint32),
                ("seq", ctypes.c_uint64), ("sent_ns", ctypes.c_uint64)]

    @staticmethod
    def type_name():
        return "vctp.SnapshotRequest.v1"


assert ctypes.sizeof(CostUpdateHeader) == 120 and CostUpdateHeader.map_seq.offset == 88
assert ctypes.sizeof(CellCost) == 288 and ctypes.alignment(CellCost) == 4
assert ctypes.sizeof(SnapshotRequest) == 24

HEADING = np.dtype([("k", "<f4"), ("f", "<f4"), ("t", "<f4"), ("u", "<f4"),
                    ("pitch", "<f4"), ("roll", "<f4"), ("rho", "<f4"), ("delta", "<f4"),
                    ("reasons", "u1"), ("unknown", "u1"), ("reserved", "<u2")])
assert HEADING.itemsize == 36
CELL = np.dtype((HEADING, 8))
FULL, RESET, SNAPSHOT_DUE = 1, 2, 16
MAP_CELL = np.dtype([("z", "<f4"), ("z_upper", "<f4"), ("confidence", "<f4"),
                     ("surface", "u1"), ("flags", "u1"), ("reserved", "<u2")])
assert MAP_CELL.itemsize == 16 and ctypes.sizeof(MapCell) == 16
assert ctypes.sizeof(MapIncrementHeader) == 88 and MapIncrementHeader.patch_i0.offset == 68
NEW_MAP = 1
SNAPSHOT = 8


def cells_of(ptr, n):
    """The n CellCosts at address ptr as a numpy array (copied out of shared memory)."""
    buf = (ctypes.c_uint8 * (n * 288)).from_address(ptr)
    return np.frombuffer(buf, dtype=CELL, count=n).copy()



def map_cells_of(ptr, n):
    """The n MapCells at address ptr as a numpy array (copied)."""
    buf = (ctypes.c_uint8 * (n * 16)).from_address(ptr)
    return np.frombuffer(buf, dtype=MAP_CELL, count=n).copy()


def stage_node(prefix, name):
    """The stage's node under `prefix` (iceoryx2's own log at Error), or exits 2
    with a message when no prefix is given (neither --prefix nor VCTP_PREFIX)."""
    if not prefix:
        print(f"{name}: give --prefix or VCTP_PREFIX", file=sys.stderr)
        sys.exit(2)
    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    config = iox2.config.default()
    config.global_cfg.prefix = iox2.FileName.new(prefix)
    return (iox2.NodeBuilder.new().name(iox2.NodeName.new(name))
            .config(config).create(iox2.ServiceType.Ipc))


def stream(node, name, payload, header, buffer, publishers):
    """A stream service with the settings of docs/ipc.md §2.1 (history 1, safe
    overflow, 8 subscribers); `header` None for a fixed payload without one."""
    b = node.service_builder(iox2.ServiceName.new(name)).publish_subscribe(payload)
    if header is not None:
        b = b.user_header(header)
    return (b.enable_safe_overflow(True).history_size(1).subscriber_max_buffer_size(buffer)
            .max_publishers(publishers).max_subscribers(8).open_or_create())


def snapshot_service(node, name, payload, header):
    """A snapshot service (request-response, docs/ipc.md §2.1, §5.4): requests
    `SnapshotRequest`, responses `header` + [`payload`]."""
    return (node.service_builder(iox2.ServiceName.new(name))
            .request_response(SnapshotRequest, iox2.Slice[payload]).response_header(header)
            .max_clients(8).max_active_requests_per_client(1).open_or_create())
