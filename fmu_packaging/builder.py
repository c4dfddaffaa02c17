"""Build a pythonfmu FMU from one of hexsim's ``*_fmu`` packages, bundled under its own name.

All pythonfmu FMUs loaded into one process share one interpreter and ``sys.modules``, so two FMUs
that bundle modules under the same name would collide, and an FMU could silently pick up the
installed development copy instead of its own. The builder therefore copies the FMU's package
and the shared ``hexsim_common`` into a private package (``_hexsim_<name>``, with ``hexsim_common``
as its subpackage ``_common``) and rewrites their absolute imports to it — the way pip vendors its
dependencies. The FMU's Python requirements are written to ``resources/requirements.txt``.

pythonfmu writes the model description and the resources; the binaries are hexsim's own FMI
runtime (:mod:`fmu_packaging.runtime`, prebuilt per platform) in place of pythonfmu's export
library, with ``resources/hexsim_python.txt`` naming the building Python for native hosts and
``resources/built_with.txt`` the packaging tool (:func:`fmu_packaging.fingerprint`). The model
description declares ``canGetAndSetFMUstate`` and ``canSerializeFMUstate``.

``bundle_as`` bundles a package under another FMU's name (the MoorDyn mooring FMU is
``mooring_fmu`` bundled as ``_hexsim_mooring_md_fmu``), so that two FMUs built from one package
can live in one process; ``exclude`` leaves package files out; ``resources`` adds files (or bytes)
to the FMU's resources folder.
"""

from __future__ import annotations

import re
import shutil
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path

from fmu_packaging import BUILT_WITH, fingerprint
from fmu_packaging.runtime import python_hints
from hexsim_common.errors import HexsimInputError
from hexsim_common.logs import get_logger

log = get_logger("build")

ROOT = Path(__file__).resolve().parent.parent
COMMON = "hexsim_common"
_REQUIREMENTS = "requirements.txt"  # resources/: the FMU's Python requirements
_PYTHON = "hexsim_python.txt"  # resources/: the building Python, for native hosts
_CODE = "hexsim_code.txt"  # resources/: sha256 of the FMU's Python sources (the runtime's loader)


def bundle_name(package: str) -> str:
    """Private import name of a package inside its FMU (``hydro_fmu`` -> ``_hexsim_hydro_fmu``)."""
    return f"_hexsim_{package}"


def _rewrite_imports(source: str, package: str, bundle: str) -> str:
    """``hexsim_common`` -> ``<bundle>._common`` and ``package`` -> ``bundle`` in ``source``."""
    source = re.sub(rf"\b{COMMON}\b", f"{bundle}._common", source)
    return re.sub(rf"(?<![\w.]){package}\b", bundle, source)


def _copy_tree(
    src: Path, dst: Path, package: str, bundle: str, exclude: Iterable[str] = ()
) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "tests", *exclude)
    shutil.copytree(src, dst, ignore=ignore)
    for py in dst.rglob("*.py"):
        py.write_text(_rewrite_imports(py.read_text(), package, bundle))


def _forget_modules(bundle: str, slave_module: str) -> None:
    import sys

    for name in [m for m in sys.modules if m == bundle or m.startswith(bundle + ".")]:
        del sys.modules[name]
    sys.modules.pop(slave_module, None)


def build_fmu(
    package: str,
    slave_module: str,
    dest: str | Path,
    requirements: Iterable[str] = ("numpy>=2", "scipy"),
    resources: Mapping[str, str | Path | bytes] | None = None,
    root: str | Path = ROOT,
    exclude: Iterable[str] = (),
    bundle_as: str | None = None,
) -> Path:
    """Build ``dest`` (an ``.fmu`` path) from ``<package>/<slave_module>.py``.

    ``resources`` maps file names inside the FMU's resources folder to files to copy there (e.g.
    a default database), or to their contents as bytes. ``root`` is the folder holding
    ``package`` (the project root by default; ``hexsim_common`` always comes from the project
    root). The slave module's name must be unique across FMUs (``hydro_slave``, not
    ``slave``): pythonfmu imports it by that name. ``exclude``: file name patterns of the
    package left out of the bundle (e.g. data shipped as a resource instead). ``bundle_as``:
    the name the package is bundled under (default ``package``; the bundle is
    :func:`bundle_name` of it). Returns the FMU path.
    """

    from pythonfmu.builder import FmuBuilder

    root = Path(root)
    src_pkg = root / package
    slave = src_pkg / f"{slave_module}.py"
    if not slave.is_file():
        raise FileNotFoundError(f"FMU slave script not found: {slave}")
    bundle = bundle_name(bundle_as or package)
    for name in (resources or {}):
        if name in (_REQUIREMENTS, _PYTHON, _CODE, BUILT_WITH) or Path(name).name != name:
            raise HexsimInputError(f"FMU resource {name!r}", "reserved or not a plain file name")
    dest = Path(dest).resolve()
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="hexsim_fmu_") as tmp:
        tmp = Path(tmp)
        pkg_dst = tmp / bundle
        _copy_tree(src_pkg, pkg_dst, package, bundle, exclude)
        _copy_tree(ROOT / COMMON, pkg_dst / "_common", package, bundle)
        (pkg_dst / slave.name).unlink()
        script = tmp / slave.name  # beside the bundle: pythonfmu imports it from its folder
        script.write_text(_rewrite_imports(slave.read_text(), package, bundle))
        extra = tmp / "extra"
        extra.mkdir()
        (extra / _REQUIREMENTS).write_text("\n".join(requirements) + "\n")
        (extra / _PYTHON).write_text(python_hints())
        (extra / BUILT_WITH).write_text(fingerprint() + "\n")
        for name, item in (resources or {}).items():
            if isinstance(item, bytes):
                (extra / name).write_bytes(item)
            else:
                shutil.copy2(item, extra / name)
        project_files = [pkg_dst, *sorted(extra.iterdir())]
        _forget_modules(bundle, slave_module)  # a bundle loaded earlier must not be reused
        try:
            out = FmuBuilder.build_FMU(
                script,
                dest=dest,
                project_files=project_files,
                canGetAndSetFMUstate=True,
                canSerializeFMUstate=True,
            )
        finally:
            # the build imported the bundle from a temporary folder: forget it, so that loading
            # the FMU later in this process imports the FMU's own copy
            _forget_modules(bundle, slave_module)
    use_hexsim_runtime(Path(out))
    log.info("built %s", out)
    return Path(out)


def _bytecode(blobs: Mapping[str, bytes]) -> dict[str, bytes]:
    """Hash-checked bytecode of the resources' Python sources, for the building Python
    (``resources/<dir>/__pycache__/<name>.<tag>.pyc``): a host on the same Python imports the
    FMU's modules without compiling them (an unpacked FMU's sources are new files each time, so
    no cache of earlier runs applies); another Python ignores them. Checked against the source's
    hash, not its time stamp (unzipping does not keep time stamps)."""
    import importlib.util
    import sys
    from importlib._bootstrap_external import _code_to_hash_pyc

    out = {}
    for name, source in blobs.items():
        if name.startswith("resources/") and name.endswith(".py"):
            folder, file = name.rsplit("/", 1)
            code = compile(source, name, "exec", dont_inherit=True)
            pyc = f"{folder}/__pycache__/{file[:-3]}.{sys.implementation.cache_tag}.pyc"
            out[pyc] = bytes(_code_to_hash_pyc(code, importlib.util.source_hash(source), True))
    return out


def _code_hash(blobs: Mapping[str, bytes]) -> str:
    """sha256 of the resources' Python sources (names and contents): FMUs with equal hashes run
    the same code, so the runtime's loader lets them share their modules in one process."""
    import hashlib

    h = hashlib.sha256()
    for name in sorted(n for n in blobs if n.startswith("resources/") and n.endswith(".py")):
        h.update(name.encode() + b"\0" + blobs[name] + b"\0")
    return h.hexdigest()


def use_hexsim_runtime(fmu: Path) -> list[str]:
    """Replace the FMU's ``binaries/`` by hexsim's prebuilt FMI runtime; the names written."""
    import zipfile

    from fmu_packaging.runtime import prebuilt

    libs = prebuilt()
    if "linux64" not in libs:
        raise FileNotFoundError("fmu_packaging/runtime/binaries/linux64/hexsim_fmi2.so is "
                                "missing (python -m fmu_packaging.runtime.build)")  # fmt: skip
    with zipfile.ZipFile(fmu) as zin:
        infos = [i for i in zin.infolist() if not i.filename.startswith("binaries/")]
        blobs = {i.filename: zin.read(i) for i in infos}
        model_id = next(
            i.filename.rsplit("/", 1)[1].rsplit(".", 1)[0]
            for i in zin.infolist()
            if i.filename.startswith("binaries/") and not i.filename.endswith("/")
        )
    written = []
    tmp = fmu.with_name(fmu.name + ".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in infos:
            zout.writestr(info, blobs[info.filename])
        for name, pyc in _bytecode(blobs).items():
            zout.writestr(name, pyc)
        zout.writestr(f"resources/{_CODE}", _code_hash(blobs) + "\n")
        for platform, lib in sorted(libs.items()):
            name = f"binaries/{platform}/{model_id}{lib.suffix}"
            zout.write(lib, name)
            written.append(name)
    tmp.replace(fmu)
    return written
