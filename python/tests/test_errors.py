"""Bad inputs raise exceptions with clear messages; nothing crashes."""
import numpy as np
import pytest

import transgesture as tg


def test_error_class():
    assert issubclass(tg.Error, RuntimeError)


def test_wrong_dtype(gen):
    with pytest.raises(TypeError, match="float32, got float64"):
        gen.generate(np.zeros(16000), rate=16000)
    with pytest.raises(TypeError, match="float32"):
        gen.create_stream().accept_waveform(np.zeros(100, dtype=np.int16), 16000)
    with pytest.raises(TypeError, match="NumPy array, got list"):
        gen.generate([0.0] * 100, rate=16000)


def test_wrong_shape_and_rate(gen):
    with pytest.raises(ValueError, match=r"1-D .*shape \(2, 8000\)"):
        gen.generate(np.zeros((2, 8000), dtype=np.float32), rate=16000)
    with pytest.raises(ValueError, match="rate is required"):
        gen.generate(np.zeros(16000, dtype=np.float32))
    with pytest.raises(ValueError, match="rate must be positive"):
        gen.generate(np.zeros(16000, dtype=np.float32), rate=0)
    with pytest.raises(tg.Error, match="no samples"):
        gen.generate(np.zeros(0, dtype=np.float32), rate=16000)


def test_nan(gen):
    x = np.zeros(16000, dtype=np.float32)
    x[100] = np.nan
    with pytest.raises(tg.Error, match="(?i)nan"):
        gen.generate(x, rate=16000)
    s = gen.create_stream()
    with pytest.raises(tg.Error, match="(?i)nan"):
        s.accept_waveform(x, 16000)


def test_missing_files(gen, tmp_path):
    with pytest.raises(tg.Error, match="nope.wav"):
        gen.generate(tmp_path / "nope.wav")
    with pytest.raises(tg.Error, match="nope.safetensors"):
        tg.Generator.load(tmp_path / "nope.safetensors")
    with pytest.raises(tg.Error, match="nope.bvh"):
        tg.read_bvh(tmp_path / "nope.bvh")


def test_corrupt_model(model, tmp_path):
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(model.read_bytes()[: 1000])
    with pytest.raises(tg.Error, match="bad.safetensors"):
        tg.Generator.load(bad)
    junk = tmp_path / "junk.safetensors"
    junk.write_bytes(b"\xff" * 64)
    with pytest.raises(tg.Error):
        tg.Generator.load(junk)


def test_unknown_precision_and_options(model):
    with pytest.raises(tg.Error, match="fp64"):
        tg.Generator.load(model, precision="fp64")
    with pytest.raises(ValueError, match="lookahead"):
        tg.Generator.load(model, lookahead=-1)
    with pytest.raises(ValueError, match="without smoothing"):
        tg.Generator.load(model, smoothing=False, lookahead=3)
    with pytest.raises(ValueError, match=r"0\.\.6 frames"):
        tg.Generator.load(model, lookahead=7)


def test_bad_bvh(tmp_path):
    p = tmp_path / "broken.bvh"
    p.write_text("HIERARCHY\nROOT hips\n{\n  OFFSET 0 0\n")
    with pytest.raises(tg.Error, match="broken.bvh"):
        tg.read_bvh(p)


def test_step_misuse(gen, model):
    s = gen.create_stream()
    with pytest.raises(ValueError, match="twice"):
        gen.step([s, s])
    other = tg.Generator.load(model)
    with pytest.raises(ValueError, match="this generator"):
        other.step([s])
    with pytest.raises(TypeError):
        gen.step([s, "x"])
