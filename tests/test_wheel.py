"""The package as a user installs it: a wheel and an sdist that ``twine check`` passes, installed and run outside
the checkout.

``python -m build`` makes both, the wheel from the sdist (in its own isolated build environment, with the build
backend pinned in ``pyproject.toml``); the wheel goes into a fresh virtual environment
(``--system-site-packages``, ``--no-deps``, with this environment's site-packages on its path for the
dependencies), and from a folder outside the checkout ``adcs-toolbox --help`` and the README's ten-line example
run against the installed copy, not the checkout.
"""

import os
import re
import site
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow


def _run(args: list, cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    # without PYTHONPATH: a checkout on it (a clean clone's run sets it) would be imported instead of the wheel
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    result = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    assert result.returncode == 0, f"{args} failed:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}"
    return result


def _readme_example() -> str:
    """The README's ten-line closed loop, as a user copies it."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme.split("## Ten lines to a closed loop", 1)[1]
    match = re.search(r"```python\n(.*?)```", section, re.DOTALL)
    assert match is not None, "the README has no ten-line example"
    return match.group(1)


@pytest.fixture(scope="module")
def dist(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    # No --sdist/--wheel: build makes the sdist, then the wheel from the sdist, so the sdist is checked complete.
    _run([sys.executable, "-m", "build", "--outdir", str(out), str(ROOT)], cwd=ROOT)
    return out


def test_build_gives_a_wheel_and_an_sdist_that_twine_passes(dist):
    wheels, sdists = sorted(dist.glob("*.whl")), sorted(dist.glob("*.tar.gz"))
    assert len(wheels) == 1 and len(sdists) == 1
    checked = _run([sys.executable, "-m", "twine", "check", "--strict", *map(str, wheels + sdists)], cwd=dist)
    assert checked.stdout.count("PASSED") == 2


def test_the_license_ships_in_both(dist):
    license_text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert "BSD 3-Clause License" in license_text
    with zipfile.ZipFile(next(dist.glob("*.whl"))) as wheel:
        names = wheel.namelist()
        shipped = [n for n in names if n.endswith("/licenses/LICENSE")]
        assert shipped, names
        assert wheel.read(shipped[0]).decode() == license_text
        metadata = wheel.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    assert "License-Expression: BSD-3-Clause" in metadata
    assert "License-File: LICENSE" in metadata
    with tarfile.open(next(dist.glob("*.tar.gz"))) as sdist:
        assert any(name.endswith("/LICENSE") for name in sdist.getnames())


def test_the_wheel_installs_and_runs_outside_the_checkout(dist, tmp_path):
    env = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", str(env)], cwd=tmp_path)
    python = env / "bin" / "python"
    # The dependencies come from this environment's site-packages (a plain path, so its editable install's own
    # .pth hooks do not run there); the package itself only from the wheel.
    env_site = Path(
        _run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"], cwd=tmp_path).stdout.strip()
    )
    (env_site / "_outer_site.pth").write_text("\n".join(site.getsitepackages()) + "\n", encoding="utf-8")
    wheel = next(dist.glob("*.whl"))
    _run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "--quiet", str(wheel)],
        cwd=tmp_path,
    )

    work = tmp_path / "user"
    work.mkdir()
    where = _run([str(python), "-c", "import adcs_toolbox; print(adcs_toolbox.__file__)"], cwd=work).stdout.strip()
    assert Path(where).resolve().is_relative_to(env.resolve()), where

    helped = _run([str(env / "bin" / "adcs-toolbox"), "--help"], cwd=work)
    assert "reproduce" in helped.stdout and "simulate" in helped.stdout

    script = work / "ten_lines.py"
    script.write_text(
        _readme_example()
        + "\nimport adcs_toolbox\nprint(adcs_toolbox.__file__)\n"
        + "print(result.signals['q'].shape, result.signals['torque'].shape)\n"
        + "print(float(np.linalg.norm(result.signals['q'][0, -1])))\n",
        encoding="utf-8",
    )
    ran = _run([str(python), str(script)], cwd=work).stdout.split("\n")
    assert Path(ran[0]).resolve().is_relative_to(env.resolve()), ran[0]
    assert ran[1] == "(1, 2001, 4) (1, 2001, 3)"
    assert abs(float(ran[2]) - 1.0) < 1e-12  # the quaternion stays a unit quaternion
