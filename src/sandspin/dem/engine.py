"""Finding LAMMPS and running an input script on it, with progress and one clear error.

Examples
--------
>>> isinstance(available(), bool)
True
"""

import os
import re
import shutil
import subprocess
import sys

INSTALL_HINT = 'install the DEM extra: pip install "sandspin[dem]"'
_THERMO = re.compile(r"^\s*(\d+)\s+([-+0-9.eE]+)")


class LammpsError(RuntimeError):
    """LAMMPS failed: the message carries the last lines of its output."""


def executable(name):
    """The program ``name`` next to this Python (a virtual environment's bin), or on the PATH."""
    here = os.path.join(os.path.dirname(sys.executable), name)
    return here if os.access(here, os.X_OK) else shutil.which(name)


def available():
    """True when the ``lmp`` program of the ``lammps`` wheel is installed."""
    return executable("lmp") is not None


def run_script(text, folder, name, ranks=1, until=None, progress=None):
    """Run the LAMMPS input ``text`` in ``folder`` (written there as ``name.in``, logged to ``name.log``).

    ``ranks`` > 1 runs it under ``mpiexec``. ``progress``, a tqdm bar, is
    moved to each thermo line's simulated time (``until`` is its end).
    Raises :class:`LammpsError` when LAMMPS fails.
    """
    lmp = executable("lmp")
    if lmp is None:
        raise ValueError(f"LAMMPS is not installed: {INSTALL_HINT}")
    script = os.path.join(folder, f"{name}.in")
    with open(script, "w") as f:
        f.write(text)
    command = [lmp, "-in", f"{name}.in", "-log", f"{name}.log", "-echo", "none"]
    if progress is None:
        command += ["-screen", "none"]
    if ranks > 1:
        mpiexec = executable("mpiexec")
        if mpiexec is None:
            raise ValueError(f"mpiexec is not installed for ranks = {ranks}: {INSTALL_HINT}")
        command = [mpiexec, "-n", str(ranks), *command]
    proc = subprocess.Popen(command, cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    tail = []
    for line in proc.stdout:
        tail = (tail + [line.rstrip()])[-30:]
        match = _THERMO.match(line)
        if progress is not None and match and until:
            progress.n = min(float(match.group(2)), until)
            progress.refresh()
    if proc.wait() != 0:
        log = os.path.join(folder, f"{name}.log")
        if os.path.exists(log):
            with open(log) as f:
                tail = f.read().splitlines()[-30:]
        errors = [line for line in tail if "ERROR" in line]
        raise LammpsError(f"LAMMPS failed on {name}.in: {errors[-1] if errors else tail[-1] if tail else 'no output'}")
