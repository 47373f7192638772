"""The project's C host (``fmi2_cosim_host``) built for linux64 and win64, and run.

:func:`build_host` compiles the host's sources (:data:`SOURCES`, one C source for both
platforms) with gcc for ``linux64`` or with mingw-w64's ``x86_64-w64-mingw32-gcc`` for
``win64``, into a folder, named by the digest of the sources, the FMI 2.0 headers and
the command line, so a second build of the same sources is a file lookup. The win64
host runs under wine (:func:`wine_setup`): a wine prefix kept in a cache folder
(``$MSDS_WINEPREFIX``, else ``${XDG_CACHE_HOME:-~/.cache}/msds-cosim/wine64-prefix``,
about 0.7 GB), created once with ``wineboot`` under a file lock (the first start costs
seconds, later sessions reuse it), and a wineserver kept alive between the runs of a
session (``wineserver -p``, ending by itself when idle). Every run has
``WINEDEBUG=-all`` and a small environment without Python variables.

:class:`HostUnavailableError` carries the one-line reason a platform cannot be used here
(a missing compiler or wine, a failing wineboot): the fixtures skip with it.
:func:`parse_report` reads the host's ``key=value`` lines (``instantiate``,
``step_time``, ``realtime``).
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path, PureWindowsPath

__all__ = ["PLATFORMS", "SOURCES", "CHost", "HostUnavailableError", "WineSetup", "build_host",
           "make_host", "parse_report", "wine_setup"]

HERE = Path(__file__).resolve().parent
#: The host's C sources and headers.
SOURCES = tuple(HERE / name for name in ("fmi2_cosim_host.c", "host_platform.c",
                                         "host_pacing.c", "host_plan.c", "host_platform.h",
                                         "host_pacing.h", "host_plan.h"))
#: Platform -> (compiler, Debian package, flags after the sources).
PLATFORMS: dict[str, tuple[str, str, tuple[str, ...]]] = {
    "linux64": ("gcc", "gcc", ("-ldl", "-lm")),
    "win64": ("x86_64-w64-mingw32-gcc", "gcc-mingw-w64-x86-64", ("-static",)),
}
_CFLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror")
#: The environment of every run: nothing of Python, the system's folders on PATH.
BASE_ENV = {"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8", "HOME": os.environ.get("HOME", "/")}


class HostUnavailableError(RuntimeError):
    """A platform's host cannot be built or run here; the message is one line."""


@dataclass(frozen=True)
class WineSetup:
    """A wine prefix ready to run win64 programs.

    Attributes
    ----------
    wine : str
        The wine loader (``wine64`` or Debian's ``wine``).
    prefix : Path
        WINEPREFIX.
    env : dict
        The run environment (:data:`BASE_ENV` with WINEPREFIX, ``WINEDEBUG=-all``).
    keep_alive : tuple of str
        ``wineserver -pN``: starts a wineserver that stays N s after its last client.
    boot_s : float
        Wall time of this session's set-up (s): ``wineboot`` when the prefix was new,
        else the start of the wineserver.
    booted : bool
        True when this session created the prefix.
    """

    wine: str
    prefix: Path
    env: dict[str, str]
    keep_alive: tuple[str, ...]
    boot_s: float
    booted: bool


@dataclass(frozen=True)
class CHost:
    """A built host and how to run it.

    Attributes
    ----------
    platform : str
        ``"linux64"`` or ``"win64"``.
    executable : Path
        The host program.
    launcher : tuple of str
        Prefix of the command line (``(wine,)`` for win64, empty for linux64).
    env : dict
        The run environment.
    before_run : tuple of str
        A command run before each run, output discarded (win64: start the wineserver
        if it has ended), or empty.
    setup_s : float
        The one-off cost of making the host runnable in this session, the compilation
        aside (s): win64, wineboot of a new prefix or the wineserver's start.
    """

    platform: str
    executable: Path
    launcher: tuple[str, ...] = ()
    env: Mapping[str, str] = field(default_factory=lambda: dict(BASE_ENV))
    before_run: tuple[str, ...] = ()
    setup_s: float = 0.0

    def native_path(self, path: Path | str) -> str:
        """``path`` (absolute, on this machine) as the host program names it: itself on
        linux64, on wine's drive ``Z:`` (the root folder) on win64."""
        path = Path(path).resolve()
        if self.platform == "win64":
            return str(PureWindowsPath("Z:\\", *path.parts[1:]))
        return str(path)

    def run(self, plan: Path, signals: Path, out: Path, env: Mapping[str, str] | None = None,
            timeout: float = 300.0) -> subprocess.CompletedProcess:
        """Run ``fmi2_cosim_host PLAN SIGNALS OUT`` (native paths), exit status not
        checked; ``env`` is added to :attr:`env`.

        stdout and stderr go to files, not pipes: a wineserver the run starts inherits
        them and would hold a pipe open for seconds after the host has ended.
        """
        env = {**self.env, **(env or {})}
        if self.before_run:
            subprocess.run(self.before_run, env=env, stdin=subprocess.DEVNULL,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=60,
                           check=False)
        command = [*self.launcher, str(self.executable),
                   *(self.native_path(p) for p in (plan, signals, out))]
        with tempfile.TemporaryFile("w+") as stdout, tempfile.TemporaryFile("w+") as stderr:
            done = subprocess.run(command, env=env, stdin=subprocess.DEVNULL, stdout=stdout,
                                  stderr=stderr, timeout=timeout, check=False,
                                  cwd=Path(out).parent)
            stdout.seek(0)
            stderr.seek(0)
            return subprocess.CompletedProcess(command, done.returncode, stdout.read(),
                                               stderr.read())


def _digest(platform: str, compiler: str, headers: Path) -> str:
    digest = hashlib.sha256(f"{platform}\0{compiler}\0{_CFLAGS}\0".encode())
    for path in (*SOURCES, *sorted(headers.glob("fmi2*.h"))):
        digest.update(f"{path.name}\0".encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def build_host(platform: str, folder: Path) -> Path:
    """Compile the host for ``platform`` into ``folder`` (if not there already).

    Returns
    -------
    Path
        ``folder/fmi2_cosim_host-<digest>`` (``.exe`` on win64).

    Raises
    ------
    HostUnavailableError
        The compiler is not on PATH.
    subprocess.CalledProcessError
        The compilation failed (a warning is an error: ``-Wall -Wextra -Werror``).
    """
    from fmus.gcc import fmi2_headers

    name, package, libraries = PLATFORMS[platform]
    compiler = shutil.which(name)
    if compiler is None:
        raise HostUnavailableError(f"{platform} C host: {name} not found on PATH "
                              f"(Debian: apt-get install {package})")
    headers = fmi2_headers()
    Path(folder).mkdir(parents=True, exist_ok=True)
    suffix = ".exe" if platform == "win64" else ""
    exe = Path(folder) / f"fmi2_cosim_host-{_digest(platform, compiler, headers)}{suffix}"
    if not exe.is_file():
        partial = exe.with_name(f".{exe.name}.{os.getpid()}.part")
        subprocess.run([compiler, *_CFLAGS, f"-I{headers}", "-o", str(partial),
                        *(str(p) for p in SOURCES if p.suffix == ".c"), *libraries],
                       check=True, capture_output=True, text=True)
        os.replace(partial, exe)
    return exe


def _wine_prefix() -> Path:
    if os.environ.get("MSDS_WINEPREFIX"):
        return Path(os.environ["MSDS_WINEPREFIX"])
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return cache / "msds-cosim" / "wine64-prefix"


def wine_setup(idle_s: int = 30) -> WineSetup:
    """A wine prefix for the win64 host, created on first use; a wineserver started.

    Parameters
    ----------
    idle_s : int
        The wineserver ends after this long without a client (s).

    Raises
    ------
    HostUnavailableError
        wine is not on PATH, or ``wineboot`` fails.
    """
    wine = shutil.which("wine64") or shutil.which("wine")
    server = shutil.which("wineserver")
    if wine is None or server is None:
        raise HostUnavailableError("win64 C host: wine not found on PATH (Debian: apt-get install "
                              "wine64)")
    prefix = _wine_prefix()
    env = {**BASE_ENV, "WINEPREFIX": str(prefix), "WINEDEBUG": "-all", "WINEARCH": "win64",
           "WINEDLLOVERRIDES": "mscoree,mshtml="}  # no Mono or Gecko installer
    prefix.parent.mkdir(parents=True, exist_ok=True)
    ready = prefix / ".msds-ready"
    started = time.perf_counter()
    booted = False
    with open(prefix.parent / f"{prefix.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # one wineboot at a time, others wait for it
        if not ready.is_file():
            shutil.rmtree(prefix, ignore_errors=True)  # a half-made prefix is redone
            with tempfile.TemporaryFile("w+") as output:  # files: see CHost.run
                done = subprocess.run([wine, "wineboot", "--init"], env=env,
                                      stdin=subprocess.DEVNULL, stdout=output, stderr=output,
                                      timeout=600, check=False)
                output.seek(0)
                text = output.read().strip().splitlines()
            if done.returncode != 0:
                reason = text[-1] if text else f"exit status {done.returncode}"
                raise HostUnavailableError(f"win64 C host: wineboot failed in {prefix}: {reason}")
            ready.write_text("wineboot done\n")
            booted = True
    keep_alive = (server, f"-p{int(idle_s)}")  # exits at once if a server is running
    subprocess.run(keep_alive, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, timeout=60, check=False)
    return WineSetup(wine, prefix, env, keep_alive, time.perf_counter() - started, booted)


def make_host(platform: str, folder: Path) -> CHost:
    """The host for ``platform`` built in ``folder``, wine set up for win64.

    Raises
    ------
    HostUnavailableError
        With the one-line reason (no compiler, no wine, wineboot failing).
    """
    exe = build_host(platform, folder)
    if platform == "linux64":
        return CHost(platform, exe)
    wine = wine_setup()
    return CHost(platform, exe, (wine.wine,), wine.env, wine.keep_alive, wine.boot_s)


def parse_report(stdout: str) -> dict[str, dict[str, float | str]]:
    """The host's ``WORD key=value ...`` lines by WORD; values as float where they parse.

    Lines that are not of this form (the human-readable summary) are left out.
    """
    found: dict[str, dict[str, float | str]] = {}
    for line in stdout.splitlines():
        word, _, rest = line.partition(" ")
        pairs = [item.partition("=") for item in rest.split()]
        if not word.isidentifier() or not pairs or any(not sep for _, sep, _ in pairs):
            continue
        values: dict[str, float | str] = {}
        for key, _, text in pairs:
            try:
                values[key] = float(text)
            except ValueError:
                values[key] = text
        found[word] = values
    return found
