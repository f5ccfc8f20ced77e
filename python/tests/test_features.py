"""BVH objects, forward kinematics, exp maps both ways, MFCC and evaluation."""
import json
import subprocess

import numpy as np
import pytest

import transgesture as tg


@pytest.fixture(scope="module")
def clip(gen, wav, tmp_path_factory):
    p = tmp_path_factory.mktemp("clip") / "clip.bvh"
    gen.generate(wav).to_bvh(p)
    return p


def test_bvh_object(clip, tmp_path):
    b = tg.read_bvh(clip)
    assert len(b.joint_names) == len(b.parents) == len(b.channels) == b.offsets.shape[0]
    assert b.parents[0] == -1 and all(p < i for i, p in enumerate(b.parents))
    assert sum(len(c) for c in b.channels) == b.num_channels == len(b.channel_names)
    assert b.values.shape == (b.num_frames, b.num_channels)
    assert b.fps == pytest.approx(30)
    out = tmp_path / "copy.bvh"
    tg.write_bvh(out, b)
    assert np.array_equal(tg.read_bvh(out).values, b.values)
    c = b.copy()
    c.values = c.values[:5] + 1.0
    assert c.num_frames == 5 and np.array_equal(c.values, b.values[:5] + 1.0)
    with pytest.raises(ValueError, match="shape"):
        c.values = np.zeros((3, 2))


def test_positions_and_expmaps_match_cli(clip, cli, tmp_path):
    b = tg.read_bvh(clip)
    subprocess.run([str(cli), "features", "positions", str(clip), "--out", str(tmp_path / "p.npy")], check=True)
    subprocess.run([str(cli), "features", "motion", str(clip), "--out", str(tmp_path / "e.npy")], check=True)
    p = tg.positions(b)
    assert p.shape == (b.num_frames, 3 * len(b.joint_names))
    assert np.array_equal(p, np.load(tmp_path / "p.npy"))
    e = tg.expmaps(b)
    assert e.shape == (b.num_frames, 3 * len(tg.joint_set(b)))
    assert np.array_equal(e.astype(np.float32), np.load(tmp_path / "e.npy"))


def test_expmaps_round_trip(clip):
    b = tg.read_bvh(clip)
    e = tg.expmaps(b, joints="upper-body")
    back = tg.from_expmaps(e, b)
    assert back.values.shape == b.values.shape
    assert np.allclose(tg.expmaps(back), e, atol=1e-9)
    assert np.allclose(tg.positions(back), tg.positions(b), atol=1e-6)


def test_mfcc():
    rng = np.random.default_rng(1)
    x = (0.1 * rng.standard_normal(16000)).astype(np.float32)
    m = tg.mfcc(x, 16000)
    assert m.dtype == np.float32 and m.shape == (31, 13) and np.isfinite(m).all()
    with pytest.raises(TypeError):
        tg.mfcc(x.astype(np.float64), 16000)


def test_evaluate_matches_cli(clip, cli, tmp_path):
    got = tg.evaluate(clip, clip)
    js = tmp_path / "e.json"
    subprocess.run([str(cli), "evaluate", "--pred", str(clip), "--gt", str(clip), "--json", str(js)],
                   check=True, capture_output=True)
    assert got == json.loads(js.read_text())
    assert got["overall"]["frames"] > 0
    with pytest.raises(tg.Error):
        tg.evaluate(clip.parent / "none", clip)


def test_stubs_cover_the_module():
    import ast
    import pathlib
    stub = pathlib.Path(tg.__file__).with_name("__init__.pyi")
    tree = ast.parse(stub.read_text())
    top = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    assert set(tg.__all__) <= top, set(tg.__all__) - top
    for cls in tree.body:
        if isinstance(cls, ast.ClassDef) and cls.name != "Error":
            stubbed = {n.name for n in cls.body if isinstance(n, ast.FunctionDef)}
            stubbed |= {n.target.id for n in cls.body if isinstance(n, ast.AnnAssign)}
            public = {a for a in dir(getattr(tg, cls.name)) if not a.startswith("_")}
            assert public <= stubbed, (cls.name, public - stubbed)
