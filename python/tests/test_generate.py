"""Generation from Python against the CLI, streams against offline, batches against streams."""
import subprocess
import wave

import numpy as np
import pytest

import transgesture as tg


def read_wav_samples(path):
    """The fixture's samples decoded here (mono 16-bit PCM, x / 32768 like libsndfile)."""
    with wave.open(str(path)) as w:
        assert w.getnchannels() == 1 and w.getsampwidth() == 2
        rate = w.getframerate()
        x = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2")
    return (x.astype(np.float32) / 32768.0), rate


def test_generate_equals_cli(gen, model, wav, cli, tmp_path):
    bvh, raw = tmp_path / "cli.bvh", tmp_path / "cli.npy"
    subprocess.run([str(cli), "generate", "--model", str(model), "--audio", str(wav), "--out", str(bvh),
                    "--raw-out", str(raw)], check=True, capture_output=True)
    out = gen.generate(wav)
    ref = tg.read_bvh(bvh)
    assert out.frames.dtype == np.float64 and out.raw.dtype == np.float32
    assert out.frames.shape == ref.values.shape == (out.num_frames, gen.info["num_channels"])
    assert out.num_frames > 30
    # The CLI writes BVH text; reading it back must give the same values bit for bit.
    mine = tmp_path / "py.bvh"
    out.to_bvh(mine)
    assert mine.read_bytes() == bvh.read_bytes()
    assert np.array_equal(tg.read_bvh(mine).values, ref.values)
    assert np.array_equal(np.load(raw), out.raw)
    assert out.fps == pytest.approx(gen.info["fps"])
    # to_bvh writes the capture rate (here the model's own) unless given another.
    assert gen.info["capture_fps"] == pytest.approx(gen.info["fps"])
    out.to_bvh(mine, fps=60)
    assert tg.read_bvh(mine).fps == pytest.approx(60)
    assert len(tg.read_bvh(mine).values) == 2 * out.num_frames - 1
    with pytest.raises(Exception, match="fps"):
        out.to_bvh(tmp_path / "bad.bvh", fps=-1)


def test_samples_equal_path(gen, wav):
    x, rate = read_wav_samples(wav)
    a, b = gen.generate(wav), gen.generate(x, rate=rate)
    assert np.array_equal(a.frames, b.frames) and np.array_equal(a.raw, b.raw)


def test_stream_random_chunks_equals_generate(gen, wav):
    x, rate = read_wav_samples(wav)
    ref = gen.generate(x, rate=rate)
    rng = np.random.default_rng(7)
    s = gen.create_stream()
    frames, raws, i = [], [], 0
    while i < len(x):
        n = int(rng.integers(1, 4000))
        s.accept_waveform(x[i:i + n], rate)  # slices are C-contiguous views: read in place
        i += n
        s.decode()
        f, r = s.get_frames(raw=True)
        assert f.shape[1] == gen.info["num_channels"]
        frames.append(f), raws.append(r)
    assert not s.done
    s.input_finished()
    s.decode()
    f, r = s.get_frames(raw=True)
    frames.append(f), raws.append(r)
    assert s.done
    assert s.get_frames().shape == (0, gen.info["num_channels"])
    assert np.array_equal(np.concatenate(frames), ref.frames)
    assert np.array_equal(np.concatenate(raws), ref.raw)
    s.reset()
    assert not s.done and s.num_frames_ready == 0


def test_step_batch_equals_decode(gen, wav):
    x, rate = read_wav_samples(wav)
    clips = [x[: len(x) // 2], x, x[len(x) // 3:]]
    refs = [gen.generate(c, rate=rate).frames for c in clips]
    streams = [gen.create_stream() for _ in clips]
    got = [[] for _ in clips]
    for s, c in zip(streams, clips):
        s.accept_waveform(c, rate)
        s.input_finished()
    while not all(s.done for s in streams):
        gen.step(streams)
        for g, s in zip(got, streams):
            g.append(s.get_frames())
    for g, r in zip(got, refs):
        assert np.array_equal(np.concatenate(g), r)


def test_info(gen):
    info = gen.info
    assert len(info["joints"]) * 3 == info["output_dim"]
    assert len(info["channels"]) == info["num_channels"]
    assert "b_head.Zrotation" in info["channels"] or any(c.endswith(".Zrotation") for c in info["channels"])
    assert info["fps"] == 30 and info["sample_rate"] == 16000
    assert info["latency_seconds"] == pytest.approx(0.0125 + 6 / 30)
    assert info["channels"] == gen.skeleton.channel_names


def test_lookahead_options(model, wav, cli, tmp_path):
    # The latency dial of `generate --lookahead K` and the server's lookahead=K: K frames of
    # look-ahead inside the model's window 13 (a one-sided fit below 6).
    default = tg.Generator.load(model)
    causal = tg.Generator.load(model, lookahead=0)
    assert causal.info["smoothing"] is True and causal.info["lookahead"] == 0
    assert causal.info["latency_seconds"] == pytest.approx(0.0125)
    three = tg.Generator.load(model, lookahead=3)
    assert three.info["smoothing_window"] == 13 and three.info["lookahead"] == 3
    assert three.info["latency_seconds"] == pytest.approx(0.0125 + 3 / 30)
    mine = three.generate(wav)
    assert not np.array_equal(mine.frames, default.generate(wav).frames)
    assert not np.array_equal(causal.generate(wav).frames, mine.frames)
    assert np.array_equal(tg.Generator.load(model, lookahead=6).generate(wav).frames, default.generate(wav).frames)
    bvh = tmp_path / "k3.bvh"
    subprocess.run([str(cli), "generate", "--model", str(model), "--audio", str(wav), "--out", str(bvh),
                    "--lookahead", "3"], check=True, capture_output=True)
    mine.to_bvh(tmp_path / "py.bvh")
    assert (tmp_path / "py.bvh").read_bytes() == bvh.read_bytes()
    x, rate = read_wav_samples(wav)
    s = three.create_stream()
    s.accept_waveform(x, rate)
    s.input_finished()
    s.decode()
    assert np.array_equal(s.get_frames(), mine.frames)
    assert tg.Generator.load(model, precision="int8").info["precision"] == "int8"
