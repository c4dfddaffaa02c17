"""pythonfmu 0.7's exit-time use-after-free is removed from the Linux binary of our FMUs."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import pythonfmu

from orchestrator.fmu_build import build_fmu
from orchestrator.pythonfmu_exit_fix import fini_array_size, patch_exit_destructor

TOY = Path(__file__).parent / "toy"
UPSTREAM = Path(pythonfmu.__file__).parent / "resources/binaries/linux64/libpythonfmu-export.so"
pytestmark = pytest.mark.skipif(not UPSTREAM.is_file(), reason="no pythonfmu Linux binary")


@pytest.fixture(scope="module")
def toy_fmu(tmp_path_factory):
    return build_fmu("toy_fmu", "toy_slave", tmp_path_factory.mktemp("fmu") / "toy.fmu", root=TOY)


def _linux_binary(fmu: Path) -> bytes:
    with zipfile.ZipFile(fmu) as z:
        (name,) = [n for n in z.namelist() if n.startswith("binaries/linux64/")]
        return z.read(name)


def test_patch_drops_only_the_exit_destructor():
    data = UPSTREAM.read_bytes()
    assert fini_array_size(data) == 16  # __do_global_dtors_aux + onLibraryUnload
    out, what = patch_exit_destructor(data)
    assert "dropped onLibraryUnload" in what
    assert fini_array_size(out) == 8
    assert len(out) == len(data) and sum(a != b for a, b in zip(data, out, strict=True)) == 1
    assert patch_exit_destructor(out) == (out, "already patched")


def test_patch_leaves_other_files_alone():
    data = Path(sys.executable).resolve().read_bytes()[:4096]
    assert patch_exit_destructor(data)[0] is data
    assert patch_exit_destructor(b"not an elf")[0] == b"not an elf"


def test_built_fmu_carries_the_patched_binary(toy_fmu):
    data = _linux_binary(toy_fmu)
    assert fini_array_size(data) == 8
    assert patch_exit_destructor(data)[1] == "already patched"


_HOST = """
from fmpy import simulate_fmu
simulate_fmu({fmu!r}, stop_time=0.02, output_interval=0.01)
print("done", flush=True)
"""


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
def test_no_invalid_read_at_exit_under_valgrind(toy_fmu, tmp_path):
    """valgrind flags the unpatched library's read of freed memory at exit; ours has none."""
    script = tmp_path / "host.py"
    script.write_text(_HOST.format(fmu=str(toy_fmu)))
    env = {"PYTHONMALLOC": "malloc", "PATH": "/usr/bin:/bin", "PYTHONPATH": str(TOY.parents[2])}
    p = subprocess.run(
        ["valgrind", "--num-callers=8", sys.executable, str(script)],
        capture_output=True, text=True, env=env, timeout=3000,
    )  # fmt: skip
    assert "done" in p.stdout, p.stderr[-2000:]
    assert "finalizePythonInterpreter" not in p.stderr
