"""examples/python/quickstart.py runs on an untrained model and writes a PNG."""
import os
import subprocess
import sys


def test_quickstart(model, wav, tmp_path):
    src = os.environ["TG_SOURCE_DIR"]
    png = tmp_path / "quick.png"
    r = subprocess.run([sys.executable, os.path.join(src, "examples", "python", "quickstart.py"),
                        "--model", str(model), "--audio", str(wav), "--out", str(png)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
