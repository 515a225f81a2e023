"""A real headless browser for the tests: Debian's Chromium, installed here when the machine has none.

CI runs as root on a machine that may be fresh, so :func:`chromium` installs ``chromium-headless-shell``
(``apt-get update``, then ``apt-get install``) when neither it nor ``chromium`` is on the PATH. The install is
idempotent (a found browser is used as it is), serialised by a lock file (two test runs at once install once)
and bounded in time; a failure fails the test that needs the browser, with apt's last lines.

:func:`render` opens a page from ``file://`` with no network, no extensions, no first-run, in a throw-away
profile, lets its script run for a virtual time budget and returns the DOM after it ran (``--dump-dom``);
:func:`screenshot` writes a PNG of it.
"""

from __future__ import annotations

import fcntl
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

PACKAGE = "chromium-headless-shell"
BINARIES = ("chromium-headless-shell", "chromium")  # Debian's headless shell, or its full browser
UPDATE_SECONDS = 300
INSTALL_SECONDS = 900
RUN_SECONDS = 60
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-extensions",
         "--mute-audio", "--hide-scrollbars")
LOCK = Path(tempfile.gettempdir()) / "bprog-tests-chromium-install.lock"


class BrowserUnavailable(RuntimeError):
    """No browser was found and installing one failed."""


def find_chromium() -> str | None:
    for name in BINARIES:
        path = shutil.which(name)
        if path:
            return path
    return None


def chromium() -> str:
    """The path of a headless Chromium, installed with apt-get if there is none."""
    found = find_chromium()
    if found:
        return found
    with open(LOCK, "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # another run may be installing it: wait for it, then look again
        found = find_chromium()
        if found:
            return found
        _apt(["apt-get", "update"], UPDATE_SECONDS)
        _apt(["apt-get", "install", "-y", "--no-install-recommends", "-o", "DPkg::Lock::Timeout=300", PACKAGE],
             INSTALL_SECONDS)
    found = find_chromium()
    if not found:
        raise BrowserUnavailable(f"apt-get installed {PACKAGE}, but none of {', '.join(BINARIES)} is on the PATH")
    return found


def _apt(argv: list[str], seconds: float) -> None:
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    try:
        done = subprocess.run(argv, capture_output=True, text=True, timeout=seconds, env=env,
                              stdin=subprocess.DEVNULL)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise BrowserUnavailable(f"{' '.join(argv)}: {exc}") from None
    if done.returncode != 0:
        tail = "\n".join((done.stdout + done.stderr).splitlines()[-8:])
        raise BrowserUnavailable(f"{' '.join(argv)} exited {done.returncode}:\n{tail}")


def _run(browser: str, url: str, extra: list[str], budget_ms: int) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
        argv = [browser, *FLAGS, f"--user-data-dir={profile}", f"--virtual-time-budget={budget_ms}", *extra, url]
        return subprocess.run(argv, capture_output=True, text=True, timeout=RUN_SECONDS,
                              stdin=subprocess.DEVNULL, env={**os.environ, "HOME": profile})


def render(browser: str, page: Path, fragment: str = "", budget_ms: int = 2000) -> str:
    """The DOM of ``page`` (opened as ``file://...#fragment``) after its script ran."""
    done = _run(browser, page.resolve().as_uri() + fragment, ["--dump-dom"], budget_ms)
    if done.returncode != 0 or "<html" not in done.stdout:
        raise AssertionError(f"chromium --dump-dom exited {done.returncode}: {done.stderr[-2000:]}")
    return done.stdout


def screenshot(browser: str, page: Path, png: Path, fragment: str = "", size: tuple[int, int] = (1000, 700),
               budget_ms: int = 2000) -> Path:
    """A PNG of ``page`` as the browser draws it, ``size`` pixels."""
    done = _run(browser, page.resolve().as_uri() + fragment,
                [f"--screenshot={png}", f"--window-size={size[0]},{size[1]}"], budget_ms)
    if done.returncode != 0 or not png.is_file():
        raise AssertionError(f"chromium --screenshot exited {done.returncode}: {done.stderr[-2000:]}")
    return png
