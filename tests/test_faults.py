"""Faults and hostile input of a run: kills and signals at random moments, damaged files, unwritable and full
disks, and work beyond the memory limit. Nothing finished is lost, a rerun gives the same result, and every
refusal is one line naming its parameter.

The report page's faults are in test_faults_report.py, the sweep's in test_faults_sweep.py.
"""

import contextlib
import json
import os
import random
import signal
import subprocess
import sys
import time
import zipfile

import numpy as np
import pytest
import xarray as xr

from sandspin.drive import drive, schedule_for
from sandspin.params import ExperimentParams, RunParams
from sandspin.protocols import tilt_then_spin

#: A physical run of 40 rotations that never stops early (its one segment is not until_steady): long
#: enough for a kill to fall before, during and after its checkpoints and its write.
PROTOCOL = 'name = "faults"\nrpm = 230\nalpha = 45\n[[segment]]\nrotations = 40\n'
RUN = ["run", "--protocol", "p.toml", "--dr-mm", "0.6", "--checkpoint", "c.npz", "--checkpoint-every", "3"]


def sandspin(*args, cwd, **kwargs):
    return subprocess.run(
        [sys.executable, "-m", "sandspin", *args], cwd=cwd, capture_output=True, text=True, timeout=600, **kwargs
    )


def start(*args, cwd):
    return subprocess.Popen(
        [sys.executable, "-m", "sandspin", *args], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def one_line(err):
    assert "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1, err
    return err.strip()


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The run of PROTOCOL never interrupted, and how long it took (the range the kills are drawn from)."""
    folder = tmp_path_factory.mktemp("whole")
    (folder / "p.toml").write_text(PROTOCOL)
    begun = time.monotonic()
    out = sandspin(*RUN, "--out", "whole.nc", cwd=folder)
    assert out.returncode == 0, out.stderr
    assert not (folder / "c.npz").exists()  # removed once the result was safe
    return xr.load_dataset(folder / "whole.nc"), time.monotonic() - begun


def _stopped_then_rerun(folder, uninterrupted, stop):
    """Start the run, ``stop(proc)`` it, run the same command again; the result must be the uninterrupted one."""
    whole, _ = uninterrupted
    (folder / "p.toml").write_text(PROTOCOL)
    proc = start(*RUN, "--out", "run.nc", cwd=folder)
    stop(proc, folder)
    _, err = proc.communicate(timeout=600)
    again = sandspin(*RUN, "--out", "run.nc", cwd=folder)
    assert again.returncode == 0, again.stderr
    xr.testing.assert_identical(xr.load_dataset(folder / "run.nc"), whole)
    assert not (folder / "c.npz").exists()
    return proc.returncode, err


KILLS = 8


@pytest.mark.slow
def test_kill_9_at_random_moments_loses_nothing_and_the_rerun_is_the_same(tmp_path, uninterrupted):
    """kill -9 at KILLS moments drawn over the run's whole length (seeded): before the first checkpoint,
    between checkpoints, while the result is written, after it; each time the rerun gives the same file."""
    _, duration = uninterrupted
    rng = random.Random(27)
    codes = []
    for i in range(KILLS):
        delay = rng.uniform(0.0, 1.1 * duration)
        folder = tmp_path / f"kill{i}"
        folder.mkdir()

        def kill(proc, folder, delay=delay):
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=delay)
            with contextlib.suppress(ProcessLookupError):
                proc.kill()

        code, _ = _stopped_then_rerun(folder, uninterrupted, kill)
        codes.append(code)
    assert -signal.SIGKILL in codes  # the kills did land inside runs


@pytest.mark.slow
@pytest.mark.parametrize("signum,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)], ids=["SIGTERM", "SIGINT"])
def test_a_signal_ends_the_run_with_one_line_no_part_file_and_the_rerun_is_the_same(
    tmp_path, uninterrupted, signum, code
):
    """The signal lands after the first checkpoint (the command is running, its handlers set), at a moment
    drawn over the rest of the run: between checkpoints, while the result is written, or after the end."""
    _, duration = uninterrupted
    rng = random.Random(int(signum))
    for i in range(3):
        folder = tmp_path / f"sig{i}"
        folder.mkdir()
        delay = rng.uniform(0.0, 0.6) * duration

        def send(proc, folder, delay=delay):
            while not (folder / "c.npz").exists() and proc.poll() is None:
                time.sleep(0.005)
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=delay)
            with contextlib.suppress(ProcessLookupError):
                proc.send_signal(signum)

        got, err = _stopped_then_rerun(folder, uninterrupted, send)
        if got != 0:
            assert got == code, err
            assert one_line(err) == "sandspin run: interrupted; resume with the same command"
        assert not [p.name for p in folder.iterdir() if p.name.endswith(".part")]


def test_a_bad_out_is_refused_before_the_work_and_the_checkpoint_is_kept(tmp_path):
    """The checkpoint of a resumed run used to be deleted before its result was written: a folder at --out
    (or an unwritable one) then lost every rotation."""
    p = RunParams(alpha=50, R_max=2.0, dR=0.05, dphi_deg=6.0)
    drive(p, schedule_for(p), checkpoint=tmp_path / "c.npz", every=1, stop_after=2)
    before = (tmp_path / "c.npz").read_bytes()
    (tmp_path / "dir.nc").mkdir()
    args = ["run", "--alpha", "50", "--R-max", "2", "--dR", "0.05", "--dphi-deg", "6", "--checkpoint", "c.npz"]
    for out, why in (("dir.nc", "it is a folder"), ("/proc/x.nc", "cannot be written to"), (".nc", "give a file")):
        got = sandspin(*args, "--out", out, cwd=tmp_path)
        assert got.returncode == 2 and why in one_line(got.stderr), got.stderr
        assert (tmp_path / "c.npz").read_bytes() == before
    done = sandspin(*args, "--out", "run.nc", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "run.nc").exists() and not (tmp_path / "c.npz").exists()


@contextlib.contextmanager
def tmpfs(folder, size, read_only=False):
    """A small tmpfs at ``folder`` (root only: skipped elsewhere)."""
    folder.mkdir()
    options = f"size={size}" + (",ro" if read_only else "")
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)], capture_output=True)
    if made.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {made.stderr.decode().strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=True)


def test_a_read_only_file_system_is_refused_before_the_work(tmp_path):
    with tmpfs(tmp_path / "ro", "1m", read_only=True):
        for args in (["run", "--out", "ro/x.nc"], ["run", "--checkpoint", "ro/c.npz"], ["figure", "5", "--out", "ro"]):
            got = sandspin(*args, cwd=tmp_path)
            assert got.returncode == 2 and "cannot be written to" in one_line(got.stderr), (args, got.stderr)


def test_a_full_disk_fails_in_one_line_keeps_the_checkpoint_and_leaves_no_part_file(tmp_path):
    """The result does not fit: exit 1, the finished state stays in the checkpoint, a rerun into room
    writes it without turning the bucket again."""
    args = ["run", "--alpha", "50", "--dR", "0.005", "--checkpoint", "c.npz"]
    with tmpfs(tmp_path / "full", "64k"):
        got = sandspin(*args, "--out", "full/run.nc", cwd=tmp_path)
        assert got.returncode == 1, got.stderr
        line = one_line(got.stderr)
        assert "cannot write 'full/run.nc'" in line and "free on its disk" in line, line
        assert os.listdir(tmp_path / "full") == []
    with np.load(tmp_path / "c.npz") as saved:
        meta = json.loads(str(saved["meta"]))
    assert meta["segment"] == len(meta["identity"]["schedule"]["segment"])  # finished: nothing left to turn
    again = sandspin(*args, "--out", "run.nc", cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    fresh = sandspin("run", "--alpha", "50", "--dR", "0.005", "--out", "fresh.nc", cwd=tmp_path)
    xr.testing.assert_identical(xr.load_dataset(tmp_path / "run.nc"), xr.load_dataset(tmp_path / "fresh.nc"))
    assert fresh.returncode == 0


def _checkpoint(folder):
    p = RunParams(alpha=50, R_max=2.0, dR=0.05, dphi_deg=6.0)
    path = folder / "good.npz"
    drive(p, schedule_for(p), checkpoint=path, every=1, stop_after=2)
    return path


def _damaged(folder):
    """Checkpoints damaged in every way a disk or a person damages them, with what the message must say."""
    good = _checkpoint(folder).read_bytes()
    crc = bytearray(good)
    crc[len(crc) // 3 : len(crc) // 3 + 64] = bytes(64)
    old = folder / "old.npz"
    with zipfile.ZipFile(folder / "good.npz") as z, zipfile.ZipFile(old, "w") as out:
        for name in z.namelist():
            data = z.read(name)
            if name == "meta.npy":  # as an earlier sandspin wrote it: no format
                meta = json.loads(str(np.load(folder / "good.npz")["meta"]))
                meta.pop("format")
                with out.open(name, "w") as f:
                    np.save(f, np.array(json.dumps(meta)))
            else:
                out.writestr(name, data)
    return {
        "empty.npz": (b"", "is not a whole checkpoint"),
        "text.npz": (b"not a checkpoint at all\n", "is not a whole checkpoint"),
        "truncated.npz": (good[: len(good) // 2], "is not a whole checkpoint"),
        "crc.npz": (bytes(crc), "is damaged"),
        "run.nc": (b"CDF\x01" + bytes(100), "is not a whole checkpoint"),
        "old.npz": (old.read_bytes(), "was written in another format"),
    }


def test_damaged_checkpoints_are_refused_in_one_line_naming_the_file(tmp_path):
    args = ["--alpha", "50", "--R-max", "2", "--dR", "0.05", "--dphi-deg", "6", "--json"]
    for name, (data, why) in _damaged(tmp_path).items():
        (tmp_path / name).write_bytes(data)
        got = sandspin("run", *args, "--checkpoint", name, cwd=tmp_path)
        assert got.returncode == 2, (name, got.stderr)
        line = one_line(got.stderr)
        assert why in line and f"checkpoint = {name!r}" in line and "allow_pickle" not in line, line
        error = json.loads(got.stdout)
        assert error["parameter"] == "checkpoint" and error["value"] == name
        assert (tmp_path / name).read_bytes() == data  # never overwritten: the user decides


@pytest.mark.parametrize(
    "text,why,parameter",
    [
        (b"\x7fELF\x02\x01\x01\x00\xd0\xff", "is not UTF-8 text", "protocol"),
        (b"rpm = 230\n[[segment]]\nrotations = 1e300\n", "rotations = 1e+300 asks for", "rotations"),
        (b"rpm = 1e308\n[[segment]]\nrotations = 2\n", "rpm = 1e+308 is out of range", "rpm"),
        (b"rpm = 230\n[[segment]]\nrotations = 2\nrpm = 1e6\n", "rpm = 1e+06 is out of range", "rpm"),
        (b"rpm = 230\n[[segment]]\nrotations = 'many'\n", "rotations = 'many' is not a number", "segment[1].rotations"),
    ],
    ids=["binary", "1e300-rotations", "overflowing-rpm", "unresolved-rpm", "string"],
)
def test_damaged_or_hostile_protocols_are_refused_in_one_line(tmp_path, text, why, parameter):
    (tmp_path / "p.toml").write_bytes(text)
    got = sandspin("run", "--protocol", "p.toml", "--json", cwd=tmp_path)
    assert got.returncode == 2, got.stderr
    assert why in one_line(got.stderr)
    assert json.loads(got.stdout)["parameter"] == parameter
    assert sorted(os.listdir(tmp_path)) == ["p.toml"]


def test_a_protocol_with_a_byte_order_mark_runs_as_without(tmp_path):
    text = b'name = "bom"\nrpm = 230\n[[segment]]\nrotations = 2\n'
    (tmp_path / "plain.toml").write_bytes(text)
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbf" + text)
    got = [sandspin("run", "--protocol", f"{n}.toml", "--dr-mm", "1", "--json", cwd=tmp_path) for n in ("plain", "bom")]
    assert [g.returncode for g in got] == [0, 0], got[1].stderr
    assert json.loads(got[0].stdout) == json.loads(got[1].stdout)


#: Each asks for more than the machine has; each is refused before anything is allocated. (argv, parameter)
OVER_THE_LIMIT = [
    (["run", "--dR", "1e-6"], "dR"),
    (["run", "--model", "2d", "--dR", "1e-3"], "dR"),
    (["run", "--dphi-deg", "0.0001"], "dphi_deg"),
    (["run", "--rotations", "100000000"], "rotations"),
    (["run", "--model", "2d", "--box", "1e6", "1e6"], "box"),
    (["run", "--R-max", "1e308"], "R_max"),
    (["run", "--rpm", "230", "--radius-cm", "1e300"], "radius_cm"),
    (["run2d", "--dR", "1e-4"], "dR"),
]


def _peak_of(argv, cwd):
    """Exit code, standard error and peak memory (kB) of the command run in a process of its own.

    The peak is the process's VmHWM: ru_maxrss would carry over, through exec, the peak of the pytest process
    that forked it (Linux keeps it across execve), which is most of a GB late in the suite."""
    code = (
        "import re, sys\n"
        "from sandspin.cli import main\n"
        f"rc = main({argv!r})\n"
        "status = open('/proc/self/status').read()\n"
        "print(re.search(r'VmHWM:\\s*(\\d+) kB', status).group(1), file=sys.stderr)\n"
        "sys.exit(rc)\n"
    )
    got = subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, timeout=600)
    *lines, peak = got.stderr.strip().splitlines()
    return got.returncode, "\n".join(lines), int(peak)


@pytest.mark.parametrize("argv,parameter", OVER_THE_LIMIT, ids=[" ".join(a[1:]) for a, _ in OVER_THE_LIMIT])
def test_work_beyond_the_memory_limit_is_refused_before_any_allocation(tmp_path, argv, parameter):
    code, err, peak_kb = _peak_of([*argv, "--json"], tmp_path)
    assert code == 2, err
    line = one_line(err)
    assert f"{parameter} = " in line and "over the limit of" in line and "--max-memory" in line, line
    assert peak_kb < 400_000  # the interpreter and its imports: nothing of the run was made
    assert os.listdir(tmp_path) == []


def test_max_memory_lowers_and_raises_the_limit(tmp_path):
    low = sandspin("run", "--dR", "0.002", "--max-memory", "10M", cwd=tmp_path)
    assert low.returncode == 2 and "over the limit of 10 MiB" in one_line(low.stderr)
    assert sandspin("run", "--dR", "0.002", "--rotations", "3", "--max-memory", "1G", cwd=tmp_path).returncode == 0
    bad = sandspin("run", "--max-memory", "lots", "--json", cwd=tmp_path)
    assert bad.returncode == 2 and json.loads(bad.stdout)["parameter"] == "max_memory"


def test_memory_does_not_grow_with_the_rotations_asked_for_nor_by_the_segment(tmp_path):
    """A run that stops after 4 rotations needs the same memory whether 100 or 100 000 were allowed, and a
    schedule of 500 one-rotation segments no more than one of 1 (it used to keep a rotation's record per
    segment: 1.06 GB; and a segment's steps at once: 1.61 GB for 100 000 rotations)."""
    peaks = {}
    for rotations in (100, 100_000):
        code, err, peaks[rotations] = _peak_of(["run", "--alpha", "45", "--rotations", str(rotations)], tmp_path)
        assert code == 0, err
    assert peaks[100_000] - peaks[100] < 20_000  # kB: the history of 4 rotations either way
    many = 'name = "many"\nalpha = 45\nrpm = 230\n' + "".join(
        f"[[segment]]\nrotations = 1\nrpm = {200 + 30 * (i % 2)}\n" for i in range(500)
    )
    (tmp_path / "many.toml").write_text(many)
    (tmp_path / "one.toml").write_text('name = "one"\nalpha = 45\nrpm = 230\n[[segment]]\nrotations = 1\n')
    segments = {}
    for name in ("one", "many"):
        code, err, segments[name] = _peak_of(["run", "--protocol", f"{name}.toml"], tmp_path)
        assert code == 0, err
    # 500 end records of 351 sites and the parsed schedule: about 2 kB a segment, not 1.6 MB.
    assert segments["many"] - segments["one"] < 500 * 20


@pytest.mark.slow
def test_the_estimate_follows_the_memory_a_run_really_takes(tmp_path):
    """The estimate's per-cell costs against a measurement: what a finer grid adds to the peak of a run
    (1D: 1 601 to 8 001 sites; 2D: 73² to 144² cells) lies between the estimate's half and the estimate
    (plus 8 MiB of the allocator's slack): the limit refuses what would not fit, and little that would."""
    from sandspin import budget
    from sandspin.params import SurfaceParams

    pairs = [
        (RunParams(dR=0.005, max_rotations=3), RunParams(dR=0.001, max_rotations=3), []),
        (SurfaceParams(dR=0.1, max_rotations=1), SurfaceParams(dR=0.05, max_rotations=1), ["--model", "2d"]),
    ]
    for coarse, fine, model in pairs:
        peaks = []
        for p in (coarse, fine):
            code, err, peak = _peak_of(
                ["run", *model, "--dR", str(p.dR), "--rotations", "1" if model else "3"], tmp_path
            )
            assert code == 0, err
            peaks.append(peak * 1024)
        added = peaks[1] - peaks[0]
        estimated = budget.estimate(fine).total - budget.estimate(coarse).total
        assert added <= estimated + 8 * 2**20 and estimated <= 2 * added + 8 * 2**20, (model, added, estimated)


def test_right_answers_or_a_refusal_at_the_edges_of_the_ranges(tmp_path):
    """α = 89.99° is inside the documented range and used to fail ("relaxation did not converge"): heights of
    tan α per unit radius outgrew a fixed tolerance. Its kink sits where the closed form puts it, within a
    grid spacing plus the closed form's own gap at 45° (docs/physics.md)."""
    from sandspin import theory

    got = sandspin("run", "--alpha", "89.99", "--json", cwd=tmp_path)
    assert got.returncode == 0, got.stderr
    out = json.loads(got.stdout)
    assert out["R_k"] is not None and out["R_k"] > out["R_c"]
    assert abs(out["R_k"] - float(theory.kink_radius(89.99, 34.0))) <= 0.01 + 0.01
    fast = sandspin("run", "--rpm", "1e308", "--json", cwd=tmp_path)
    assert fast.returncode == 2 and json.loads(fast.stdout)["parameter"] == "rpm"
    coarse = sandspin("run", "--rpm", "2000", "--json", cwd=tmp_path)  # R_k would come out 0 on this grid
    assert coarse.returncode == 2 and "grid spacing" in one_line(coarse.stderr)


def test_a_closed_reader_ends_the_command_quietly(tmp_path):
    got = subprocess.run(
        f"{sys.executable} -m sandspin materials --json | head -c 5", shell=True, capture_output=True, text=True
    )
    assert got.stdout == '{"san' and "Traceback" not in got.stderr and got.stderr == ""


def test_api_save_does_not_make_missing_folders(tmp_path):
    import sandspin as api

    ds = api.run(ExperimentParams(dr_mm=1.0), tilt_then_spin(alpha=45, rpm=230, rotations=3))
    with pytest.raises(ValueError, match="does not exist"):
        api.save(ds, tmp_path / "typo" / "run.nc")
    assert not (tmp_path / "typo").exists()


#: The small reproduction of the report tests, into the folder given, with the command line's signal handling.
REPRODUCE = f"""
import faulthandler, signal, sys
faulthandler.register(signal.SIGUSR1, all_threads=True)  # where it is, should a signal not end it
sys.path.insert(0, {os.path.dirname(os.path.abspath(__file__))!r})
from sandspin.cli import _signals_as_exceptions
from small_reproduction import reproduce_small

with _signals_as_exceptions():
    reproduce_small(sys.argv[1])
"""


def _reproduction(folder):
    """What a reproduction found: its claims and every figure's numbers (not its times or its date)."""
    summary = json.loads((folder / "summary.json").read_text())
    figures = {name: {k: v for k, v in f.items() if k != "paths"} for name, f in summary["figures"].items()}
    return json.loads((folder / "claims.json").read_text()), figures


def _whole_files(folder):
    """Every file a stopped reproduction left is whole: JSON parses, NetCDF loads; no .part after a signal."""
    for path in folder.iterdir():
        if path.suffix == ".json":
            json.loads(path.read_text())
        elif path.suffix == ".nc":
            xr.load_dataset(path)
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".part"))


@pytest.mark.slow
def test_reproduce_stopped_at_random_moments_reruns_to_the_same_numbers(tmp_path):
    """kill -9 twice and SIGTERM once, at moments drawn over the reproduction's length: what it had written
    is whole, and the same command again continues where it stopped (the parts it had finished are taken as
    they are) and gives the same claims and figures (and tidies the .part files)."""
    script = tmp_path / "reproduce.py"
    script.write_text(REPRODUCE)
    begun = time.monotonic()
    subprocess.run([sys.executable, str(script), str(tmp_path / "whole")], check=True, timeout=900)
    duration = time.monotonic() - begun
    whole = _reproduction(tmp_path / "whole")
    rng = random.Random(1999)
    for i, signum in enumerate([signal.SIGKILL, signal.SIGKILL, signal.SIGTERM]):
        folder = tmp_path / f"stopped{i}"
        proc = subprocess.Popen([sys.executable, str(script), str(folder)], stderr=subprocess.PIPE, text=True)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=rng.uniform(0.2, 0.9) * duration)
        proc.send_signal(signum)
        try:
            _, err = proc.communicate(timeout=600)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGUSR1)
            time.sleep(2)
            proc.kill()
            pytest.fail(f"{signum!r} did not end the reproduction in 600 s; its threads:\n{proc.communicate()[1]}")
        assert proc.returncode in (0, 1, -signal.SIGKILL), (signum, proc.returncode, err)  # 1: the script lets it out
        left = _whole_files(folder)
        if signum == signal.SIGTERM and proc.returncode == 1:
            assert left == [] and "_Interrupted" in err
        finished = sorted(p.stem for p in (folder / ".parts").glob("*.json"))
        made = {n: (folder / f"{n}.png").stat().st_mtime_ns for n in finished if (folder / f"{n}.png").exists()}
        subprocess.run([sys.executable, str(script), str(folder)], check=True, timeout=900)
        assert _whole_files(folder) == []
        assert _reproduction(folder) == whole
        # It went on where it stopped: each part finished before the signal was taken, not made again.
        resumed = json.loads((folder / "summary.json").read_text())["provenance"]["resumed"]
        assert sorted(resumed) == finished and not (folder / ".parts").exists()
        assert all((folder / f"{n}.png").stat().st_mtime_ns == t for n, t in made.items())


@pytest.mark.slow
def test_a_signal_inside_a_compiled_kernel_s_callback_is_still_one_line(tmp_path):
    """A schedule of many short segments spends its time in and out of Numba's dispatcher, where a signal
    raised in Python's handler arrives wrapped in a SystemError: it is still an interruption (143, one line).
    Seen with a million one-rotation segments, before the wrapped error was recognised."""
    many = 'name = "many"\nalpha = 45\nrpm = 230\n' + "".join(
        f"[[segment]]\nrotations = 1\nrpm = {200 + 30 * (i % 2)}\n" for i in range(20000)
    )  # a minute's work: every signal lands inside it
    (tmp_path / "many.toml").write_text(many)
    rng = random.Random(143)
    for signum, code in [(signal.SIGTERM, 143), (signal.SIGINT, 130)] * 3:
        proc = start("run", "--protocol", "many.toml", "--dr-mm", "1", cwd=tmp_path)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=rng.uniform(2.0, 5.0))
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == code, err
        assert one_line(err) == "sandspin run: interrupted; resume with the same command"
