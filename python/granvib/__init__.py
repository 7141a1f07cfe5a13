"""GRANVIB: vibrofluidized granular beds in LAMMPS and in an exact event-driven engine.

``granvib.lammps(...)`` returns a ``lammps.lammps`` instance (Debian's python3-lammps) with every
GRANVIB style registered; ``granvib.register(lmp)`` does the same for an existing instance.
Run with Debian's ``/usr/bin/python3`` (it sees python3-lammps, numpy and matplotlib).
"""
import ctypes
import os
from pathlib import Path

__all__ = ["lammps", "register", "styles", "library_path", "repo_root", "build_dir",
           "die_with_parent", "stop_process"]
__version__ = "0.1.0"

_lib = None


def repo_root() -> Path:
    """The checkout this module lives in (python/granvib/__init__.py -> repo)."""
    return Path(__file__).resolve().parents[2]


def build_dir() -> Path:
    """Build folder: $GRANVIB_BUILD, else <repo>/build."""
    return Path(os.environ.get("GRANVIB_BUILD", repo_root() / "build")).resolve()


def library_path() -> Path:
    """libgranvib.so: $GRANVIB_LIB, else <build>/lib/libgranvib.so."""
    env = os.environ.get("GRANVIB_LIB")
    path = Path(env) if env else build_dir() / "lib" / "libgranvib.so"
    if not path.exists():
        raise FileNotFoundError(
            f"libgranvib.so not found at {path}; build first (tools/build.sh) or set GRANVIB_LIB")
    return path


def _library():
    global _lib
    if _lib is None:
        # liblammps must be loaded first and globally, as python3-lammps does; libgranvib links
        # to the same soname, so both share one LAMMPS library.
        import lammps as _lmp_mod  # noqa: F401
        lib = ctypes.CDLL(str(library_path()), mode=ctypes.RTLD_GLOBAL)
        lib.granvib_register.argtypes = [ctypes.c_void_p]
        lib.granvib_register.restype = ctypes.c_int
        lib.granvib_style_list.argtypes = []
        lib.granvib_style_list.restype = ctypes.c_char_p
        _lib = lib
    return _lib


def styles():
    """[(kind, name), ...] for every GRANVIB style."""
    text = _library().granvib_style_list().decode()
    return [tuple(line.split(" ", 1)) for line in text.splitlines() if line]


def register(lmp):
    """Register the GRANVIB styles with an existing lammps.lammps instance; returns it."""
    n = _library().granvib_register(lmp.lmp)
    if n < 0:
        raise RuntimeError("granvib_register failed")
    return lmp


def lammps(*args, **kwargs):
    """A lammps.lammps instance (same arguments) with the GRANVIB styles registered."""
    from lammps import lammps as _lammps
    _library()
    return register(_lammps(*args, **kwargs))


def die_with_parent():
    """preexec_fn for engine subprocesses: the child gets SIGTERM when its parent dies, even by
    SIGKILL (Linux prctl PR_SET_PDEATHSIG), so a killed sweep or `granvib run` leaves no
    orphaned engine computing into its run folder (the hard engine checkpoints on SIGTERM)."""
    import signal
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)    # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass


def stop_process(proc, timeout):
    """Ask an engine subprocess to stop (SIGTERM: the hard engine checkpoints, mpirun stops its
    ranks); kill it if it has not exited after `timeout` seconds."""
    import subprocess
    proc.terminate()
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
