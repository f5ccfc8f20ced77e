#!/usr/bin/python3
"""Writes the safetensors golden file and fuzz seeds, by hand (struct + json, no safetensors
package), then reads them back with an independent minimal reader into torch tensors.

Outputs (committed):
  tests/fixtures/safetensors/golden.safetensors   every dtype we support, metadata with escapes
  fuzz/seeds/safetensors/small.safetensors    one F32 tensor, no metadata
  fuzz/seeds/safetensors/meta_only.safetensors  metadata, one empty tensor
  fuzz/seeds/safetensors/all_dtypes.safetensors  a copy of the golden file

Half values come from numpy.float16 and bfloat16 values from torch.bfloat16 (both round to
nearest even), so the C++ test checks its own conversions against them.
Run: /usr/bin/python3 tests/reference/make_safetensors_golden.py
"""
import json
import struct
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[2]

# The values the C++ test expects (tests/test_safetensors.cpp repeats them).
F32 = [0.5, -1.25, 3.0, 1e-3, 65504.0, -0.0]  # shape [2, 3]
F64 = [1.0 / 3.0, -2.5e-300, 1e300]  # shape [3]
F16_SRC = [1.0, 1.0 / 3.0, -65504.0, 2.0 ** -24, 0.1, 70000.0]  # shape [3, 2]; 70000 -> inf
BF16_SRC = [1.0, 1.0 / 3.0, 3.14159265, -1e-40]  # shape [4]
I8 = [-128, 0, 127]
U8 = [0, 200, 255]
I32 = [-2147483648, 2147483647]
I64 = [-(2 ** 63), 2 ** 63 - 1, 42]
SCALAR = 7.0  # F32, shape []
METADATA = {"format": "pt", "quote\"and\\slash": "line\nbreak\ttab", "unicode": "h\u00e9llo \u65e5\u672c"}


def bf16(values):
    return torch.tensor(values, dtype=torch.float32).to(torch.bfloat16).view(torch.int16).numpy().view("<u2")


def to_half(values):
    with np.errstate(over="ignore"):  # 70000 overflowing to inf is intended
        return np.array(values, "<f4").astype("<f2").tobytes()


def tensors():
    # (name, dtype, shape, raw little-endian bytes); order here = order in the buffer.
    return [
        ("weights.f64", "F64", [3], np.array(F64, "<f8").tobytes()),
        ("layer.i64", "I64", [3], np.array(I64, "<i8").tobytes()),
        ("matrix", "F32", [2, 3], np.array(F32, "<f4").tobytes()),
        ("scalar", "F32", [], np.array([SCALAR], "<f4").tobytes()),
        ("ints.i32", "I32", [2], np.array(I32, "<i4").tobytes()),
        ("half", "F16", [3, 2], to_half(F16_SRC)),
        ("brain.bf16", "BF16", [4], bf16(BF16_SRC).tobytes()),
        ("empty", "F32", [2, 0], b""),
        ("bytes.u8", "U8", [3], np.array(U8, "<u1").tobytes()),
        ("bytes.i8", "I8", [3], np.array(I8, "<i1").tobytes()),
        ("caf\u00e9", "F32", [1], np.array([2.0], "<f4").tobytes()),  # non-ASCII name
    ]


def write(path, items, metadata):
    header, buf = {}, b""
    for name, dtype, shape, raw in items:
        header[name] = {"dtype": dtype, "shape": shape, "data_offsets": [len(buf), len(buf) + len(raw)]}
        buf += raw
    if metadata is not None:
        header["__metadata__"] = metadata  # last, unlike our writer, to test key order
    text = json.dumps(header).encode("utf-8")  # ensure_ascii: exercises \\u escapes
    text += b" " * (-(8 + len(text)) % 8)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(struct.pack("<Q", len(text)) + text + buf)


TORCH_DTYPES = {"F64": torch.float64, "F32": torch.float32, "F16": torch.float16,
                "BF16": torch.bfloat16, "I64": torch.int64, "I32": torch.int32,
                "I8": torch.int8, "U8": torch.uint8}


def read(path):
    """Independent minimal reader: returns ({name: torch.Tensor}, metadata)."""
    data = path.read_bytes()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8:8 + n].decode("utf-8"))
    buf = data[8 + n:]
    metadata = header.pop("__metadata__", {})
    out = {}
    for name, info in header.items():
        b, e = info["data_offsets"]
        raw = bytearray(buf[b:e])
        t = torch.frombuffer(raw, dtype=TORCH_DTYPES[info["dtype"]]) if raw else \
            torch.empty(0, dtype=TORCH_DTYPES[info["dtype"]])
        out[name] = t.reshape(info["shape"])
    return out, metadata


def check_golden(path):
    t, meta = read(path)
    assert meta == METADATA, meta
    assert torch.equal(t["matrix"], torch.tensor(F32, dtype=torch.float32).reshape(2, 3))
    assert torch.equal(t["weights.f64"], torch.tensor(F64, dtype=torch.float64))
    assert t["half"].flatten().view(torch.int16).numpy().view("<u2").tobytes() == to_half(F16_SRC)
    assert torch.isinf(t["half"][2, 1]) and t["half"][0, 0] == 1.0
    assert torch.equal(t["brain.bf16"], torch.tensor(BF16_SRC).to(torch.bfloat16))
    assert t["layer.i64"].tolist() == I64 and t["ints.i32"].tolist() == I32
    assert t["bytes.u8"].tolist() == U8 and t["bytes.i8"].tolist() == I8
    assert t["scalar"].shape == () and t["scalar"].item() == SCALAR
    assert t["empty"].shape == (2, 0) and t["caf\u00e9"].tolist() == [2.0]
    print("half bits:", [hex(x) for x in t["half"].flatten().view(torch.int16).numpy().view("<u2")])
    print("bf16 bits:", [hex(x) for x in t["brain.bf16"].view(torch.int16).numpy().view("<u2")])


def main():
    golden = ROOT / "tests/fixtures/safetensors/golden.safetensors"
    write(golden, tensors(), METADATA)
    check_golden(golden)
    seeds = ROOT / "fuzz/seeds/safetensors"
    write(seeds / "small.safetensors", [("w", "F32", [2], np.array([1.0, -2.0], "<f4").tobytes())], None)
    write(seeds / "meta_only.safetensors", [("e", "I64", [0], b"")], {"k": "v"})
    (seeds / "all_dtypes.safetensors").write_bytes(golden.read_bytes())
    for p in [golden, seeds / "small.safetensors", seeds / "meta_only.safetensors"]:
        read(p)
        print(p.relative_to(ROOT), p.stat().st_size, "bytes")


if __name__ == "__main__":
    main()
