"""`cmake --install` puts the package where the interpreter finds it under the prefix."""
import os
import subprocess
import sys


def test_installed_package_imports(model, tmp_path):
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", os.environ["TG_BUILD_DIR"], "--prefix", str(prefix)], check=True,
                   capture_output=True)
    site = prefix / os.environ["TG_PY_INSTALL_DIR"]
    pkg = site / "transgesture"
    assert (pkg / "__init__.py").is_file() and (pkg / "__init__.pyi").is_file()
    assert any(p.name.startswith("_transgesture") and p.suffix == ".so" for p in pkg.iterdir())
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(site)
    code = ("import sys, transgesture as tg; print(tg.__file__); "
            f"g = tg.Generator.load({str(model)!r}); print(g.info['fps'])")
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0].startswith(str(pkg)), r.stdout
    assert float(r.stdout.splitlines()[1]) == 30.0
