"""Numpy arrays inside JSON as {"__ndarray__": "<base64 of the .npy bytes>"} (thesis 3.1.5)."""

from __future__ import annotations

import base64
import binascii
import io
import math

import numpy as np

from foothold_recorder.errors import RecordingFormatError

# The key that marks an encoded array; the thesis extended JSON the same way (section 3.1.5).
NDARRAY_KEY = '__ndarray__'
# .npy format: 6-byte magic, 2 version bytes, then a little-endian header length
# (2 bytes in version 1.0, 4 bytes in 2.0/3.0). numpy.lib.format documents the layout.
_NPY_MAGIC = b'\x93NUMPY'
_NPY_PREAMBLE_BYTES = 8
# Parsed headers keyed by their bytes: arrays of one recording share a handful of headers, and
# parsing a header (a Python literal) costs several times more than decoding the array itself.
_HEADER_CACHE: dict[bytes, tuple[tuple[int, ...], bool, np.dtype]] = {}
_HEADER_CACHE_MAX = 4096


def encode_ndarray(array: np.ndarray) -> dict[str, str]:
    """Encode an array as the JSON object {NDARRAY_KEY: base64(np.save bytes)}."""
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, np.ascontiguousarray(array), allow_pickle=False)
    return {NDARRAY_KEY: base64.b64encode(buffer.getvalue()).decode('ascii')}


def is_encoded_ndarray(value: object) -> bool:
    """Tell whether a decoded JSON value is an encoded array object."""
    return isinstance(value, dict) and len(value) == 1 and NDARRAY_KEY in value


def decode_ndarray(value: object, where: str) -> np.ndarray:
    """Decode an encoded array object (read-only result); raise RecordingFormatError if bad."""
    if not is_encoded_ndarray(value):
        raise RecordingFormatError(f'{where}: expected an object {{"{NDARRAY_KEY}": "<base64>"}}')
    text = value[NDARRAY_KEY]
    if not isinstance(text, str):
        raise RecordingFormatError(f'{where}: "{NDARRAY_KEY}" must be a base64 string')
    try:
        raw = base64.b64decode(text, validate=True)
    except (binascii.Error, ValueError) as err:
        raise RecordingFormatError(f'{where}: invalid base64 ({err})') from err
    return _decode_npy(raw, where)


def _decode_npy(raw: bytes, where: str) -> np.ndarray:
    """Decode .npy bytes without pickles, checking that the data length matches the header."""
    if raw[:6] != _NPY_MAGIC or len(raw) < _NPY_PREAMBLE_BYTES + 2:
        raise RecordingFormatError(f'{where}: not numpy .npy data (bad magic)')
    major = raw[6]
    length_bytes = 2 if major == 1 else 4
    start = _NPY_PREAMBLE_BYTES + length_bytes
    header_length = int.from_bytes(raw[_NPY_PREAMBLE_BYTES:start], 'little')
    header = raw[start : start + header_length]
    parsed = _HEADER_CACHE.get(header)
    if parsed is None:
        parsed = _parse_header(raw[: start + header_length], major, where)
        if len(_HEADER_CACHE) < _HEADER_CACHE_MAX:
            _HEADER_CACHE[header] = parsed
    shape, fortran_order, dtype = parsed
    if dtype.hasobject:
        raise RecordingFormatError(f'{where}: object arrays are not allowed')
    count = math.prod(shape)
    offset = start + header_length
    if len(raw) - offset != count * dtype.itemsize:
        raise RecordingFormatError(
            f'{where}: array data is {len(raw) - offset} bytes, header says '
            f'{count * dtype.itemsize} (truncated or corrupt)'
        )
    flat = np.frombuffer(raw, dtype=dtype, count=count, offset=offset)
    return flat.reshape(shape, order='F' if fortran_order else 'C')


def _parse_header(prefix: bytes, major: int, where: str) -> tuple[tuple[int, ...], bool, np.dtype]:
    """Parse a .npy header with numpy's own (safe, literal-only) parser."""
    stream = io.BytesIO(prefix)
    try:
        np.lib.format.read_magic(stream)
        if major == 1:
            return np.lib.format.read_array_header_1_0(stream)
        return np.lib.format.read_array_header_2_0(stream)
    except (ValueError, SyntaxError, TypeError) as err:
        raise RecordingFormatError(f'{where}: bad .npy header ({err})') from err
