"""Two Python threads sharing one Generator give the same frames as one thread, and generate
releases the GIL (another Python thread runs during the call). Speed-ups are for benchmarks,
not tests: nothing here is timed against a threshold."""
import sys
import threading
import time
import wave

import numpy as np
import pytest



@pytest.fixture(scope="module")
def long_audio(wav):
    with wave.open(str(wav)) as w:
        x = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2").astype(np.float32) / 32768
    return np.tile(x, 10)  # ~28 s: a call lasts long enough for another thread to run


def run_threads(fn, n_threads, calls):
    results = [[] for _ in range(n_threads)]

    def work(k):
        for _ in range(calls):
            results[k].append(fn())

    threads = [threading.Thread(target=work, args=(k,)) for k in range(n_threads)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return [r for rs in results for r in rs]


def test_two_threads_same_frames(gen, long_audio):
    fn = lambda: gen.generate(long_audio, rate=16000)  # noqa: E731
    ref = fn()
    outs = run_threads(fn, 2, 2)
    assert len(outs) == 4
    for o in outs:
        assert np.array_equal(o.frames, ref.frames) and np.array_equal(o.raw, ref.raw)


def test_python_runs_during_generate(gen, long_audio):
    # Load-independent: with a 1 s switch interval, another Python thread can only run during
    # the call (a few hundred ms) if generate releases the GIL.
    counter = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            counter[0] += 1

    old = sys.getswitchinterval()
    sys.setswitchinterval(1.0)
    try:
        t = threading.Thread(target=count)
        t.start()
        time.sleep(0.01)
        before = counter[0]
        for _ in range(5):
            gen.generate(long_audio, rate=16000)
        moved = counter[0] - before
        stop.set()
        t.join()
    finally:
        sys.setswitchinterval(old)
    assert moved > 1000, f"a Python thread counted {moved} during generate: is the GIL released?"
