"""The package as users install it (issue 30): a wheel, built from a copy of the source, that carries every file
a koala command or a documented example names, and that works in a fresh venv with the checkout out of reach.

The contents check builds the wheel alone (a few seconds) and runs with the suite. The install test (marked
``wheel``: build, a fresh venv, its dependencies from constraints.txt through pip's cache, then ``koala reproduce
--quick``) takes about a minute, so ``.ci/run`` runs it as its own step, beside ``make test``
(``make wheel-test``). Out of reach means: the commands run from a temporary folder with ``PYTHONPATH`` unset,
``bprog`` and ``koala`` import from the venv, and a ``sitecustomize`` in the venv audits every file opened and
folder listed (``sys.addaudithook``) and notes any path under the checkout, which fails the test.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from conftest import ROOT, SPECS

SOURCE_IGNORED = (".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache", ".hypothesis",
                  "report", "_build", "tests", "bench")
SHIPPED = {"specs/examples": "bprog/_examples", "docs/notebooks": "bprog/_notebooks", "specs/koala": "koala/_specs"}
AUDIT = '''\
import os, sys
_CHECKOUT = {checkout!r}
_LOG = {log!r}
_busy = []


def _audit(event, args):
    if _busy or event not in ("open", "os.listdir", "os.scandir") or not args or not isinstance(args[0], (str, bytes, os.PathLike)):
        return
    path = os.path.abspath(os.fsdecode(args[0]))
    if path == _CHECKOUT or path.startswith(_CHECKOUT + os.sep):
        _busy.append(1)
        try:
            with open(_LOG, "a", encoding="utf-8") as log:
                log.write(event + " " + path + "\\n")
        finally:
            _busy.pop()


sys.addaudithook(_audit)
'''


def build(tmp: Path, *kinds: str) -> Path:
    """Build the distributions ``kinds`` (``--sdist``, ``--wheel``; none: both, the wheel from the sdist) from a
    copy of the source in ``tmp``, without build isolation (the venv's pinned setuptools); the output folder."""
    source = tmp / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(*SOURCE_IGNORED))
    out = tmp / "dist"
    done = subprocess.run([sys.executable, "-m", "build", "--no-isolation", *kinds, "--outdir", str(out), str(source)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return out


def shipped_files(folder: str) -> list[str]:
    """The files of a shipped folder of the checkout, relative to it."""
    return sorted(p.relative_to(ROOT / folder).as_posix() for p in (ROOT / folder).rglob("*")
                  if p.is_file() and "__pycache__" not in p.parts)


def named_by_koala() -> set[Path]:
    """The spec files koala's commands name: the experiment's settings, the module constants under the specs
    folder (the abstraction's spec), and every behaviour ``koala run NAME`` takes."""
    from koala.experiment.config import SPECS as KOALA_SPECS, ExperimentConfig
    from koala.experiment.hierarchy import places

    config = ExperimentConfig()
    paths = {value for value in vars(config).values() if isinstance(value, Path)} | {places.PLACES_SPEC}
    files = {p for p in paths if p.is_file()} | {f for p in paths if p.is_dir() for f in p.glob("*.yaml")}
    return {f.relative_to(KOALA_SPECS) for f in files}


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    (found,) = build(tmp_path_factory.mktemp("wheel"), "--wheel").glob("*.whl")
    return found


def test_the_wheel_carries_every_spec_koala_names_and_every_shipped_file(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    named = named_by_koala()
    assert {"proximity_map.yaml", "light_map.yaml", "hierarchy/places.yaml",
            "behaviours/obstacle_avoidance.yaml"} <= {p.as_posix() for p in named}
    assert not [p for p in named if f"koala/_specs/{p.as_posix()}" not in names]
    for folder, packaged in SHIPPED.items():
        missing = [f for f in shipped_files(folder) if f"{packaged}/{f}" not in names]
        assert not missing, f"the wheel lacks {folder}/ files: {missing}"
    assert {"bprog/py.typed", "koala/py.typed", "bprog/__main__.py", "koala/__main__.py"} <= names
    assert not [n for n in names if n.startswith(("specs/", "docs/", "tests/"))]  # nothing at the top but packages


def run(venv: Path, cwd: Path, *argv: str, timeout: float = 120) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    done = subprocess.run([str(venv / "bin" / argv[0]), *argv[1:]], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)
    assert done.returncode == 0, f"{argv}: {done.stdout[-2000:]}{done.stderr[-2000:]}"
    return done.stdout


@pytest.mark.wheel
def test_the_wheel_works_in_a_fresh_venv_out_of_the_checkout(tmp_path):
    dist = build(tmp_path)  # the sdist, and the wheel built from it
    (wheel,) = dist.glob("*.whl")
    assert len(list(dist.glob("*.tar.gz"))) == 1
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=120)
    run(venv, tmp_path, "python", "-m", "pip", "install", "-q", "--disable-pip-version-check",
        "-c", str(ROOT / "constraints.txt"), str(wheel), timeout=600)
    log = tmp_path / "checkout-reads.log"
    site = Path(run(venv, tmp_path, "python", "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])").strip())
    (site / "sitecustomize.py").write_text(AUDIT.format(checkout=str(ROOT), log=str(log)))
    work = tmp_path / "work"
    work.mkdir()
    run(venv, work, "python", "-c", f"open({str(ROOT / 'README.md')!r}).close()")  # the audit sees a read
    assert log.read_text() == f"open {ROOT / 'README.md'}\n"
    log.unlink()

    where = run(venv, work, "python", "-c", "import bprog, koala; print(bprog.__file__); print(koala.__file__)")
    assert all(Path(line).is_relative_to(site) for line in where.split()), where
    version = run(venv, work, "bprog", "--version").strip()
    assert version == f"bprog {installed_version()}" and run(venv, work, "koala", "--version").strip() == \
        version.replace("bprog", "koala")
    run(venv, work, "bprog", "examples", "copy", "sprinkler", ".")
    answer = run(venv, work, "bprog", "ask", "sprinkler.yaml", "P(Rain | Wet=wet)")
    assert [line.split()[:2] for line in answer.splitlines()[1:]] == [["no", "0.292"], ["yes", "0.708"]]
    assert run(venv, work, "python", "-m", "bprog", "examples", "list").count("\n") == len(
        list((SPECS / "examples").rglob("*.yaml"))) + 1
    run(venv, work, "koala", "reproduce", "--quick", "--quiet", "--out", "r", timeout=600)
    assert "Fig" in (work / "r" / "report.md").read_text() and (work / "r" / "results.json").is_file()
    ran = run(venv, work, "koala", "run", "obstacle_avoidance", "--sim", "--steps", "30",
              "--map", "r/learned/proximity_map.yaml")  # a shipped behaviour, by name, on the map just learned
    assert ran.startswith("30 steps"), ran
    assert not log.exists(), f"the installed package read the checkout: {log.read_text()[:2000]}"


def installed_version() -> str:
    from importlib.metadata import version

    return version("bprog")
