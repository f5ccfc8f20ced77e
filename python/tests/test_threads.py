"""Two Python threads sharing one Generator: same frames as one thread, and they run in
parallel (generate releases the GIL). Runs alone under CTest (RUN_SERIAL); the machine may
still be shared, so the thread speed-up is judged against two processes doing the same work."""
import os
import subprocess
import sys
import threading
import time
import warnings
import wave

import numpy as np
import pytest

import transgesture as tg

CHILD = """
import sys, time, numpy as np, transgesture as tg
gen = tg.Generator.load(sys.argv[1]); x = np.load(sys.argv[2]); n = int(sys.argv[3])
gen.generate(x, rate=16000); sys.stdout.write("ready\\n"); sys.stdout.flush(); sys.stdin.readline()
t0 = time.perf_counter()
for _ in range(n): gen.generate(x, rate=16000)
print(time.perf_counter() - t0)
"""


@pytest.fixture(scope="module")
def long_audio(wav):
    with wave.open(str(wav)) as w:
        x = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2").astype(np.float32) / 32768
    return np.tile(x, 10)  # ~28 s: a call takes long enough to time


def run_threads(fn, n_threads, calls):
    results = [[] for _ in range(n_threads)]

    def work(k):
        for _ in range(calls):
            results[k].append(fn())

    threads = [threading.Thread(target=work, args=(k,)) for k in range(n_threads)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return time.perf_counter() - t0, [r for rs in results for r in rs]


def run_processes(model, npy, n_procs, calls):
    """Wall time of n_procs processes doing `calls` generate calls each, started together."""
    env = dict(os.environ)
    ps = [subprocess.Popen([sys.executable, "-c", CHILD, str(model), str(npy), str(calls)], env=env,
                           stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True) for _ in range(n_procs)]
    for p in ps:
        assert p.stdout.readline().strip() == "ready"
    for p in ps:
        p.stdin.write("go\n")
        p.stdin.flush()
    times = [float(p.communicate()[0]) for p in ps]
    assert all(p.returncode == 0 for p in ps)
    return max(times)


def test_two_threads_same_frames_and_parallel(gen, model, long_audio, tmp_path):
    fn = lambda: gen.generate(long_audio, rate=16000)  # noqa: E731
    ref = fn()
    t0 = time.perf_counter()
    for _ in range(3):
        fn()
    n = max(2, int(0.4 / ((time.perf_counter() - t0) / 3)))  # ~0.8 s of work per measurement
    npy = tmp_path / "x.npy"
    np.save(npy, long_audio)
    seen = []
    for _ in range(3):  # the machine is shared: the best of three attempts counts
        serial1, outs1 = run_threads(fn, 1, 2 * n)
        parallel, outs2 = run_threads(fn, 2, n)
        serial2, _ = run_threads(fn, 1, 2 * n)
        for o in outs1 + outs2:
            assert np.array_equal(o.frames, ref.frames) and np.array_equal(o.raw, ref.raw)
        # Against the faster serial run: a load spike during one serial run cannot fake a pass.
        r_threads = parallel / min(serial1, serial2)
        # What this machine allows right now: two processes vs one (no GIL between them).
        r_procs = run_processes(model, npy, 2, n) / run_processes(model, npy, 1, 2 * n)
        seen.append((round(r_threads, 3), round(r_procs, 3)))
        # Held GIL: r_threads ~ 1 whatever the load; released: r_threads ~ r_procs. An attempt
        # counts only if two processes did run in parallel (r_procs < 0.8); it passes when the
        # threads are clearly below 1: under 0.85, or nearer r_procs than 1.
        if r_procs < 0.8 and r_threads < max(0.85, (1 + r_procs) / 2):
            return
    if all(r_procs >= 0.8 for _, r_procs in seen):
        # Not even two processes ran clearly faster than one (other jobs hold the cores): no
        # speed-up can be measured now; test_python_runs_during_generate checks the GIL release
        # independently of load. Reported as a warning, with the numbers.
        warnings.warn(f"no parallelism available for a speed-up check (threads, processes): {seen}")
        return
    pytest.fail(f"(2 threads / 1 thread, 2 processes / 1 process): {seen}: is the GIL released?")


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
