"""Structure check of MAT v5/v7 files before :func:`scipy.io.loadmat` reads them.

scipy's compiled MAT reader trusts the sizes it reads, and a damaged file can crash
the interpreter (a segmentation fault, not an exception); :func:`check_v5` walks
the element tree first, so that :mod:`pipeline.logs.mat` can refuse a damaged file
with a clear error.
"""

from __future__ import annotations

import struct
import zlib

__all__ = ["DamagedMatError", "check_v5"]


class DamagedMatError(Exception):
    """A MAT v5 file whose element sizes do not fit (raised before scipy reads it)."""


#: MAT v5 data type -> item size [bytes]
_ITEM = {1: 1, 2: 1, 3: 2, 4: 2, 5: 4, 6: 4, 7: 4, 9: 8, 12: 8, 13: 8, 16: 1, 17: 2, 18: 4}
_MI_MATRIX, _MI_COMPRESSED = 14, 15
_MAX_DEPTH = 32
_MAX_INFLATE = 4 * 2**30


def check_v5(raw: bytes) -> bytes:
    """Walk the element tree of a MAT v5/v7 file and check every size against its container.

    scipy's compiled MAT reader trusts the sizes it reads, and a damaged file can
    crash the interpreter (a segmentation fault, not an exception), so sizes are
    checked here first: each element must fit in its parent, a numeric array's
    data must hold exactly prod(dims) items, struct and cell arrays must hold
    their elements. Compressed variables are inflated (bounded) and checked too.

    Returns the file with its compressed variables replaced by the inflated,
    checked elements (``raw`` itself when nothing was compressed), so that scipy
    does not inflate them a second time.
    """
    if len(raw) < 128:
        raise DamagedMatError("shorter than the 128-byte header")
    endian = raw[126:128]
    if endian not in (b"IM", b"MI"):
        raise DamagedMatError(f"bad endian indicator {endian!r}")
    u32 = struct.Struct("<I" if endian == b"IM" else ">I").unpack_from

    def tag(buf: bytes, pos: int, end: int) -> tuple[int, int, int, int]:
        """(type, nbytes, data start, next element) of the element at ``pos``."""
        if pos + 8 > end:
            raise DamagedMatError(f"element tag at byte {pos} runs past its container")
        w = u32(buf, pos)[0]
        if w >> 16:  # small data element: type and size packed in 4 bytes, data in the next 4
            n = w >> 16
            if n > 4:
                raise DamagedMatError(f"small element at byte {pos} claims {n} bytes")
            return w & 0xFFFF, n, pos + 4, pos + 8
        typ, n = w, u32(buf, pos + 4)[0]
        start = pos + 8
        if start + n > end:
            raise DamagedMatError(f"element at byte {pos} claims {n} bytes, past its container")
        nxt = start + n if typ == _MI_COMPRESSED else start + ((n + 7) & ~7)
        return typ, n, start, min(nxt, end)

    def ints(buf: bytes, start: int, n: int) -> list[int]:
        fmt = ("<" if endian == b"IM" else ">") + f"{n // 4}i"
        return list(struct.unpack_from(fmt, buf, start))

    def data_of(buf: bytes, pos: int, end: int, count: int, what: str) -> int:
        typ, n, _, nxt = tag(buf, pos, end)
        if typ not in _ITEM:
            raise DamagedMatError(f"{what}: unknown data type {typ}")
        if n != count * _ITEM[typ]:
            raise DamagedMatError(f"{what}: {n} bytes for {count} items of {_ITEM[typ]} bytes")
        return nxt

    def matrix(buf: bytes, start: int, end: int, depth: int) -> None:
        if depth > _MAX_DEPTH:
            raise DamagedMatError("variables nested too deeply")
        if start == end:  # empty matrix (e.g. an empty cell)
            return
        typ, n, d, pos = tag(buf, start, end)
        if typ != 6 or n != 8:
            raise DamagedMatError("array flags missing")
        flags = u32(buf, d)[0]
        cls, is_complex = flags & 0xFF, bool(flags & 0x0800)
        typ, n, d, pos = tag(buf, pos, end)
        if typ != 5 or n < 8 or n % 4:
            raise DamagedMatError("array dimensions missing")
        dims = ints(buf, d, n)
        if any(x < 0 for x in dims):
            raise DamagedMatError(f"negative dimension {dims}")
        count = 1
        for x in dims:
            count *= x
        typ, n, d, pos = tag(buf, pos, end)  # array name
        if typ not in (1, 2, 16) and n:
            raise DamagedMatError("array name missing")
        if cls in (4, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15):  # char, numeric
            pos = data_of(buf, pos, end, count, "array data")
            if is_complex:
                data_of(buf, pos, end, count, "imaginary part")
        elif cls == 1:  # cell
            if count * 8 > end - pos:
                raise DamagedMatError(f"cell array of {count} elements in {end - pos} bytes")
            for _ in range(count):
                typ, n, d, pos = tag(buf, pos, end)
                if typ != _MI_MATRIX:
                    raise DamagedMatError("cell element is not a matrix")
                matrix(buf, d, d + n, depth + 1)
        elif cls in (2, 3):  # struct, object
            if cls == 3:
                _, _, _, pos = tag(buf, pos, end)  # class name
            typ, n, d, pos = tag(buf, pos, end)
            if typ != 5 or n != 4:
                raise DamagedMatError("struct field name length missing")
            flen = ints(buf, d, 4)[0]
            typ, n, d, pos = tag(buf, pos, end)
            if flen <= 0 or n % flen:
                raise DamagedMatError("struct field names damaged")
            nfields = n // flen
            if count * nfields * 8 > end - pos:
                raise DamagedMatError(f"struct of {count}x{nfields} fields in {end - pos} bytes")
            for _ in range(count * nfields):
                typ, n, d, pos = tag(buf, pos, end)
                if typ != _MI_MATRIX:
                    raise DamagedMatError("struct field is not a matrix")
                matrix(buf, d, d + n, depth + 1)
        elif cls == 5:  # sparse: ir, jc, pr (, pi)
            for _ in range(3 + is_complex):
                _, _, _, pos = tag(buf, pos, end)
        # function handles and opaque objects (16, 17): sizes checked at the top level only

    pieces: list[bytes] = []  # the file's top-level elements, compressed ones inflated
    inflated = False

    def elements(buf: bytes, pos: int, end: int, depth: int) -> None:
        nonlocal inflated
        while pos < end:
            if end - pos < 8 and not any(buf[pos:end]):
                return  # trailing padding
            typ, n, d, nxt = tag(buf, pos, end)
            if typ == _MI_MATRIX:
                matrix(buf, d, d + n, depth)
            elif typ == _MI_COMPRESSED:
                if depth > 0:
                    raise DamagedMatError("compressed element inside a compressed element")
                z = zlib.decompressobj()
                try:
                    inner = z.decompress(buf[d : d + n], _MAX_INFLATE)
                except zlib.error as e:
                    raise DamagedMatError(f"compressed variable at byte {pos}: {e}") from None
                if not z.eof:
                    raise DamagedMatError(f"compressed variable at byte {pos} is cut short")
                elements(inner, 0, len(inner), depth + 1)
                pieces.append(inner)
                inflated = True
                pos = nxt
                continue
            if depth == 0:
                pieces.append(buf[pos:nxt])
            pos = nxt

    elements(raw, 128, len(raw), 0)
    return raw[:128] + b"".join(pieces) if inflated else raw
