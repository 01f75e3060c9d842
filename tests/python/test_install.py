"""`cmake --install <build> --prefix P` puts the module into P's site-packages, and it imports
and renders from there alone (the build's python/ folder not on the path)."""

import os
import subprocess
import sys
from pathlib import Path



def test_the_installed_module_imports_from_the_prefix(volclip, build_dir, tmp_path):
    prefix = tmp_path / "prefix"
    result = subprocess.run(["cmake", "--install", str(build_dir), "--prefix", str(prefix)],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, f"cmake --install: exit code {result.returncode}\n{result.stdout}\n{result.stderr}"

    inits = sorted(prefix.rglob("volclip/__init__.py"))
    assert len(inits) == 1, f"volclip/__init__.py under {prefix}: {inits}"
    site = inits[0].parent.parent
    relative = site.relative_to(prefix).as_posix()
    assert relative.startswith("lib/python3") and relative.endswith(("site-packages", "dist-packages")), \
        f"installed into {relative}, not a site-packages folder of the prefix"
    assert list((site / "volclip").glob("_volclip*.so")), f"no extension beside {inits[0]}"

    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP")}
    env["PYTHONPATH"] = str(site)
    env["PYTHONNOUSERSITE"] = "1"
    code = (
        "import sys, numpy as np, volclip\n"
        "print(volclip.__file__)\n"
        "assert not any(p.rstrip('/').endswith('build/python') for p in sys.path), sys.path\n"
        "vol = volclip.Volume.from_array(np.pad(np.ones((8, 8, 8), np.float32) * 100, 4), np.eye(4))\n"
        "rgba = volclip.Scene(vol).render(size=(16, 16))\n"
        "assert rgba.shape == (16, 16, 4) and rgba[..., 3].max() > 0\n"
    )
    # From a folder with no volclip in it, so that the current directory cannot supply one.
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path,
                         timeout=120)
    assert run.returncode == 0, f"import from the prefix: exit code {run.returncode}\n{run.stderr}"
    imported = Path(run.stdout.strip().splitlines()[0]).resolve()
    assert prefix.resolve() in imported.parents, f"volclip imported from {imported}, not from {prefix}"
    assert (build_dir / "python").resolve() not in imported.parents
