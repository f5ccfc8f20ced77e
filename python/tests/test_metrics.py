"""Metrics on arrays and in-memory Bvh objects agree with the folder version and with their
definitions (docs/evaluation.md)."""
import numpy as np
import pytest

import transgesture as tg


@pytest.fixture(scope="module")
def pair(gen, wav, tmp_path_factory):
    d = tmp_path_factory.mktemp("metrics")
    out = gen.generate(wav)
    out.to_bvh(d / "pred.bvh")
    gt = out.bvh.copy()
    v = gt.values.copy()
    v[:, 10:] += 5.0 * np.sin(np.arange(len(v)) / 7.0)[:, None]  # a different "ground truth"
    gt.values = v
    tg.write_bvh(d / "gt.bvh", gt)
    return d / "pred.bvh", d / "gt.bvh"


def test_evaluate_bvh_equals_evaluate_on_files(pair):
    pred, gt = pair
    files = tg.evaluate(pred, gt)
    mem = tg.evaluate_bvh([tg.read_bvh(pred)], [tg.read_bvh(gt)], names=["pred"])
    assert mem["overall"] == files["overall"]
    assert mem["overall"]["frames"] > 0
    assert mem["overall"]["expmap"]["std_ratio"] != 1.0  # the two motions differ
    with pytest.raises(ValueError):
        tg.evaluate_bvh([tg.read_bvh(pred)], [])


def test_array_metrics_follow_their_definitions():
    fps = 30.0
    t = np.arange(60) / fps
    p = np.stack([t ** 3, np.zeros_like(t), np.zeros_like(t)], axis=1)  # one joint, x = t^3
    assert tg.average_jerk(p, fps) == pytest.approx(6.0, rel=1e-9)      # d3/dt3 t^3 = 6
    acc = np.mean(np.abs(np.diff(p[:, 0], 2))) * fps ** 2
    assert tg.average_acceleration(p, fps) == pytest.approx(acc, rel=1e-9)
    speeds = tg.joint_speeds(p, fps)
    assert speeds.shape == (59,)
    np.testing.assert_allclose(speeds, np.abs(np.diff(p[:, 0])) * fps, rtol=1e-12)
    assert tg.hellinger_distance(speeds, speeds) == pytest.approx(0.0, abs=1e-12)
    assert tg.hellinger_distance(np.zeros(10), np.full(10, 5.0), 0.05) == pytest.approx(1.0)
    e = np.array([[0.0, 1.0], [2.0, 3.0]])
    s = tg.expmap_stats(e)
    assert s["mean"] == pytest.approx(1.5) and s["std"] == pytest.approx(1.0)
    with pytest.raises(ValueError):
        tg.average_jerk(p, 0.0)
    with pytest.raises(ValueError):
        tg.average_jerk(np.zeros(5), fps)
