"""Hostile files and folders: every bad input is one line on stderr, exit status 2, no
traceback, and nothing written; no reader waits forever or reads until memory runs out."""

import json
import os
import resource
import subprocess
import sys

import pytest

import aether_fdm.optimize as optimize
import aether_fdm.simulate as simulate
import aether_fdm.validate as validate
from aether_fdm.errors import InputError
from aether_fdm.io import files as storage
from aether_fdm.io.cli import run
from aether_fdm.io.scenario import load_scenario, shipped_scenarios
from aether_fdm.mavlink import load_signing_key

SEGMENT = {"airspeed_mps": 25.0, "heading_deg": 180.0, "pitch_deg": 0.0}
SCHEDULE = {"format": "aether-schedule/1", "segment_hours": 2.0, "segments": [SEGMENT] * 12}
MEMORY_LIMIT = 2 * 1024**3  # a reader that reads /dev/zero to the end fails fast instead of filling the machine


def cli(module, args, capsys):
    status = run(module.main, [str(a) for a in args])
    out, err = capsys.readouterr()
    return status, out, err


def command(*args, cwd=None):
    """A command in its own process, with its address space capped (see MEMORY_LIMIT)."""

    def cap_memory():
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))

    return subprocess.run(
        [sys.executable, "-m", *[str(a) for a in args]],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
        preexec_fn=cap_memory,
    )


def assert_one_line_error(status, err, *needles):
    assert status == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for needle in needles:
        assert needle in err, err


@pytest.fixture
def schedule_file(tmp_path):
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(SCHEDULE))
    return path


# --- what a reader reads: regular files only, each kind up to its limit -------------------


def special_file(tmp_path, kind):
    if kind == "fifo":
        path = tmp_path / "pipe"
        os.mkfifo(path)  # nobody writes to it: a reader that opens it waits forever
        return path
    return f"/dev/{kind}"


def argv_reading(kind_of_file, path, tmp_path, schedule):
    """The command line that makes a command read ``path`` as ``kind_of_file``."""
    out = ["--out", tmp_path / "out", "--quiet"]
    if kind_of_file == "schedule":
        return ["aether_fdm.simulate", "--schedule", path, *out]
    if kind_of_file == "scenario":
        return ["aether_fdm.optimize", "--scenario", path, *out]
    if kind_of_file == "base":
        mine = tmp_path / "mine.toml"
        mine.write_text(f'base = "{path}"\nname = "mine"\n')
        return ["aether_fdm.optimize", "--scenario", mine, *out]
    if kind_of_file == "signing key":
        return [
            "aether_fdm.fly",
            "--schedule",
            schedule,
            "--mavlink",
            "udpout:127.0.0.1:9",
            "--signing-key",
            path,
            *out,
        ]
    return ["aether_fdm.replay", path, "--mavlink", "udpout:127.0.0.1:9", "--quiet"]


@pytest.mark.slow
@pytest.mark.parametrize(
    "kind_of_file, special",
    [
        ("schedule", "zero"),
        ("schedule", "urandom"),
        ("schedule", "fifo"),
        ("scenario", "zero"),
        ("scenario", "fifo"),
        ("base", "zero"),
        ("base", "fifo"),
        ("signing key", "urandom"),
        ("signing key", "fifo"),
        ("tlog", "zero"),
        ("tlog", "fifo"),
    ],
)
def test_devices_and_fifos_are_refused_without_reading_them(tmp_path, schedule_file, kind_of_file, special):
    path = special_file(tmp_path, special)
    proc = command(*argv_reading(kind_of_file, path, tmp_path, schedule_file), cwd=tmp_path)
    what = "a FIFO" if special == "fifo" else "a character device"
    assert_one_line_error(proc.returncode, proc.stderr, f"{path}: is {what}, not a")
    if kind_of_file == "base":
        assert f"mine.toml: base: {path}" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_a_folder_is_not_a_schedule(tmp_path, capsys):
    status, _, err = cli(simulate, ["--schedule", tmp_path, "--out", tmp_path / "out"], capsys)
    assert_one_line_error(status, err, f"{tmp_path}: is a folder, not a schedule file")


@pytest.mark.slow
@pytest.mark.parametrize(
    "kind_of_file, limit",
    [("schedule", "8 MiB"), ("scenario", "1 MiB"), ("base", "1 MiB"), ("signing key", "4 KiB"), ("tlog", "256 MiB")],
)
def test_files_over_their_kinds_limit_are_refused_by_size(tmp_path, schedule_file, kind_of_file, limit):
    """Sparse files: the size is refused before a byte is read (the limit is in the error)."""
    path = tmp_path / "huge"
    with open(path, "wb") as f:
        f.truncate(storage.INPUT_LIMITS["scenario" if kind_of_file == "base" else kind_of_file] + 1)
    proc = command(*argv_reading(kind_of_file, path, tmp_path, schedule_file), cwd=tmp_path)
    assert_one_line_error(proc.returncode, proc.stderr, f"{path}: ", f"is over the {limit} limit for a")
    assert not (tmp_path / "out").exists()


def test_a_file_that_says_it_is_empty_is_still_read_only_up_to_the_limit(monkeypatch):
    """Files under /proc report size 0: the limit holds on what is read, not on st_size."""
    monkeypatch.setitem(storage.INPUT_LIMITS, "signing key", 64)
    assert os.stat("/proc/self/status").st_size == 0
    with pytest.raises(InputError, match=r"^--signing-key /proc/self/status: over the 64 B limit"):
        load_signing_key("/proc/self/status")


def test_binary_that_is_not_utf8_is_named(tmp_path, capsys):
    path = tmp_path / "plan.json"
    path.write_bytes(b'{"format": "\xff"}')
    status, _, err = cli(simulate, ["--schedule", path, "--out", tmp_path / "out"], capsys)
    assert_one_line_error(status, err, f"{path}: not UTF-8 text (byte 12)")


# --- what the parsers make of it: every failure is the one-line error ---------------------


@pytest.mark.parametrize(
    "text, message",
    [
        ("[" * 100000 + "]" * 100000, "invalid JSON: nested too deeply"),
        ('{"a": ' * 100000 + "1" + "}" * 100000, "invalid JSON: nested too deeply"),
        ('{"format": "aether-schedule/1", "segment_hours": ' + "9" * 5000 + "}", "invalid JSON: Exceeds the limit"),
        ("{not json", "invalid JSON: Expecting property name"),
    ],
)
def test_json_parser_failures_are_one_line(tmp_path, capsys, text, message):
    path = tmp_path / "plan.json"
    path.write_text(text)
    status, _, err = cli(simulate, ["--schedule", path, "--out", tmp_path / "out"], capsys)
    assert_one_line_error(status, err, f"{path}: {message}")
    assert "set_int_max_str_digits" not in err and not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "text, message",
    [
        ("a = " + "[" * 100000 + "]" * 100000, "invalid TOML: nested too deeply"),
        ('base = "seed"\n[optimizer]\nparticles = ' + "9" * 5000 + "\n", "invalid TOML: Exceeds the limit"),
        ('base = "seed"\n"two\\nlines" = 1\n', '"two\\nlines": unknown section or key'),
    ],
)
def test_toml_parser_failures_are_one_line(tmp_path, capsys, text, message):
    path = tmp_path / "mine.toml"
    path.write_text(text)
    status, _, err = cli(optimize, ["--scenario", path, "--out", tmp_path / "out", "--quiet"], capsys)
    assert_one_line_error(status, err, f"{path}: {message}")


def test_huge_values_are_shortened_in_errors(tmp_path, capsys):
    path = tmp_path / "plan.json"
    path.write_text(json.dumps({**SCHEDULE, "segment_hours": ["x\ny"] * 100000}))
    status, _, err = cli(simulate, ["--schedule", path, "--out", tmp_path / "out"], capsys)
    assert_one_line_error(status, err, f'{path}: segment_hours: expected a number, got ["x\\ny", "x\\ny",')
    assert len(err) < 200


# --- duplicate keys ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, key",
    [
        (
            '{"format": "aether-schedule/1", "segment_hours": 2.0, "segment_hours": 3.0, "segments": ['
            + json.dumps(SEGMENT)
            + "]}",
            "segment_hours",
        ),
        (
            '{"format": "aether-schedule/1", "segment_hours": 2.0, "segments": '
            '[{"airspeed_mps": 25, "heading_deg": 0, "heading_deg": 90, "pitch_deg": 0}]}',
            "heading_deg",
        ),
        ('{"format": "aether-schedule/1", "metrics": {"cost": 1, "cost": 2}}', "cost"),
    ],
)
def test_a_key_given_twice_is_refused_by_name(tmp_path, capsys, text, key):
    """JSON leaves duplicate keys open and Python keeps the last: a schedule with
    segment_hours 2.0 then 3.0 would fly 36 h in silence."""
    path = tmp_path / "plan.json"
    path.write_text(text)
    status, _, err = cli(simulate, ["--schedule", path, "--out", tmp_path / "out"], capsys)
    assert_one_line_error(status, err, f"{path}: {key}: duplicate key")
    assert not (tmp_path / "out").exists()


# --- base = ... ------------------------------------------------------------------------------


def test_a_relative_base_is_found_beside_the_file_that_names_it(tmp_path, monkeypatch):
    conf, elsewhere = tmp_path / "conf", tmp_path / "elsewhere"
    conf.mkdir()
    elsewhere.mkdir()
    base = 'base = "seed"\nname = "{}"\n[battery]\ncapacity = {{ value = {}, unit = "kWh" }}\n'
    (conf / "common.toml").write_text(base.format("common", 60))
    (elsewhere / "common.toml").write_text(base.format("decoy", 70))  # in the current folder: not the one meant
    (conf / "mine.toml").write_text('base = "common.toml"\nname = "mine"\n')
    monkeypatch.chdir(elsewhere)
    assert load_scenario(conf / "mine.toml").battery.capacity_wh == 60000.0
    monkeypatch.chdir(tmp_path)
    assert load_scenario("conf/mine.toml").battery.capacity_wh == 60000.0


def test_a_missing_base_names_the_file_and_the_key(tmp_path, capsys):
    mine = tmp_path / "mine.toml"
    mine.write_text('base = "x"\nname = "mine"\n')
    status, _, err = cli(optimize, ["--scenario", mine, "--out", tmp_path / "out", "--quiet"], capsys)
    shipped = ", ".join(shipped_scenarios())
    assert_one_line_error(status, err, f'error: {mine}: base: no such scenario "x" (shipped: {shipped})')


# --- output folders: every failure is the one-line error, and nothing is left behind ---------

FAST = ["--particles", "12", "--iterations", "2", "--quiet"]


def entries(folder):
    return sorted(p.name for p in folder.iterdir())


@pytest.fixture
def tmpfs(tmp_path):
    """tmpfs(name, options) mounts a tmpfs at tmp_path / name (root only: skipped elsewhere)."""
    mounted = []

    def mount(name, options="size=64m"):
        target = tmp_path / name
        target.mkdir()
        proc = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", target], capture_output=True, text=True)
        if proc.returncode:
            pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip()}")
        mounted.append(target)
        return target

    yield mount
    for target in reversed(mounted):
        subprocess.run(["umount", "-l", target], check=False)


def test_out_below_a_file_is_refused(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    status, _, err = cli(optimize, ["--out", tmp_path / "notes.txt" / "run", *FAST], capsys)
    assert_one_line_error(status, err, "--out is below", "notes.txt, which is not a folder")
    assert entries(tmp_path) == ["notes.txt"]


def test_an_empty_out_is_refused_not_the_current_folder(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, _, err = cli(optimize, ["--out", "", *FAST], capsys)
    assert_one_line_error(status, err, "argument --out: must name a folder")
    assert entries(tmp_path) == []


@pytest.mark.parametrize("out", ["/proc/aether-run", "/proc/self", "/sys/aether-run"])
def test_out_where_no_folder_can_be_made_is_refused(tmp_path, capsys, out):
    status, _, err = cli(optimize, ["--out", out, *FAST], capsys)
    assert_one_line_error(status, err, f"{out}: --out: cannot make a folder in")


def test_out_on_a_read_only_filesystem_is_refused(tmp_path, tmpfs, capsys):
    ro = tmpfs("ro", "ro,size=1m")
    for out in (ro, ro / "run"):
        status, _, err = cli(optimize, ["--out", out, *FAST], capsys)
        assert_one_line_error(status, err, f"{out}: --out: cannot make a folder in {ro}: Read-only file system")


@pytest.mark.slow
def test_out_in_a_folder_without_write_permission_is_refused(tmp_path):
    """Root ignores mode bits: the command runs without CAP_DAC_OVERRIDE, as a user would."""
    if os.geteuid() != 0 or not os.path.exists("/usr/bin/setpriv"):
        pytest.skip("needs root and setpriv to drop the capability that ignores mode bits")
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    argv = ["setpriv", "--bounding-set=-dac_override,-dac_read_search", sys.executable, "-m", "aether_fdm.optimize"]
    proc = subprocess.run([*argv, "--out", locked / "run", *FAST], capture_output=True, text=True, timeout=300)
    assert_one_line_error(proc.returncode, proc.stderr, f"--out: cannot make a folder in {locked}: Permission denied")
    assert entries(locked) == []


@pytest.mark.slow
@pytest.mark.parametrize("size, figures", [("200k", False), ("450k", True)])
def test_a_full_disk_is_one_line_and_leaves_nothing(tmp_path, tmpfs, capsys, size, figures):
    """200 kB is full before trajectory.csv is written, 450 kB before the figures are."""
    full = tmpfs("full", f"size={size}")
    args = ["--out", full / "run", *FAST] + ([] if figures else ["--no-figures"])
    status, _, err = cli(optimize, args, capsys)
    assert_one_line_error(status, err, f"{full / 'run'}: cannot write ", ": No space left on device")
    assert entries(full) == []


@pytest.mark.slow
def test_out_that_is_a_mount_point_is_written_and_rewritten(tmp_path, tmpfs, capsys):
    """The staging folder is made on the target's filesystem (inside it), so the final move
    is a rename, not a copy across devices."""
    mnt = tmpfs("mnt")
    assert cli(optimize, ["--out", mnt, "--no-figures", *FAST], capsys)[0] == 0
    plan = [storage.MANIFEST, "best.json", "convergence.csv", "metrics.json", "trajectory.csv"]
    assert entries(mnt) == plan
    before = (mnt / "best.json").read_bytes()
    assert cli(optimize, ["--out", mnt, "--no-figures", "--seed", "4", "--force", *FAST], capsys)[0] == 0
    assert (mnt / "best.json").read_bytes() != before and entries(mnt) == plan


# --- two runs into one folder -----------------------------------------------------------------


def hidden(*folders):
    """Hidden entries but a run's manifest: staging folders left behind."""
    return [p.name for f in folders for p in f.iterdir() if p.name.startswith(".") and p.name != storage.MANIFEST]


def racer_argv(command, out, seed, schedule):
    if command is optimize:
        return ["--out", out, "--seed", seed, "--no-figures", *FAST]
    return ["--schedule", schedule, "--out", out, "--seed", seed, "--hours", "0.02", "--no-figures", "--quiet"]


def contents(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


@pytest.mark.slow
@pytest.mark.parametrize("command", [optimize, validate], ids=["optimize", "validate"])
@pytest.mark.parametrize("existing", [False, True], ids=["new", "existing"])
def test_a_run_that_finds_another_runs_files_at_commit_fails_and_keeps_them(
    tmp_path, capsys, monkeypatch, schedule_file, command, existing
):
    """The rival starts and finishes while this run is about to move its files in."""
    out = tmp_path / "run"
    if existing:
        out.mkdir()
    real_commit = storage.OutputDir.commit
    rival = {}

    def commit_after_a_rival(self):
        if not rival:  # this run's commit: the rival runs first (its own commit is the real one)
            rival["status"] = "running"
            rival["status"] = run(command.main, [str(a) for a in racer_argv(command, out, 7, schedule_file)])
            rival["files"] = contents(out)
        return real_commit(self)

    monkeypatch.setattr(storage.OutputDir, "commit", commit_after_a_rival)
    status, _, err = cli(command, racer_argv(command, out, 3, schedule_file), capsys)
    assert rival["status"] in (0, 4)  # validate: 4 when the schedule does not survive 6-DoF
    assert_one_line_error(status, err, f"{out}: another run wrote into --out while this one worked")
    assert contents(out) == rival["files"] and hidden(out, tmp_path) == []


@pytest.mark.slow
def test_two_runs_started_together_into_one_new_folder(tmp_path):
    """Without the commit-time check both exited 0 in 4 of 10 tries, one replacing the
    other's files; now exactly one wins, whatever the interleaving."""
    for attempt in range(2):
        out = tmp_path / f"run{attempt}"
        argv = [sys.executable, "-m", "aether_fdm.optimize", "--out", out, "--no-figures", *FAST]
        procs = [
            subprocess.Popen([*argv, "--seed", seed], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            for seed in ("1", "2")
        ]
        results = [p.communicate(timeout=600) for p in procs]
        codes = [p.returncode for p in procs]
        assert sorted(codes) == [0, 2], results
        loser_err = results[codes.index(2)][1]
        assert loser_err.count("\n") == 1 and "Traceback" not in loser_err, loser_err
        assert json.loads((out / "best.json").read_text())["seed"] == 1 + codes.index(0)
        assert hidden(out, tmp_path) == []


# --- signals and the staging folders of runs that died -----------------------------------------

DRIVER = """
import os, signal, sys
from aether_fdm import optimize
from aether_fdm.io import files as storage
from aether_fdm.io.cli import run
{patch}
sys.exit(run(optimize.main, sys.argv[1:]))
"""


def driven(patch, *args):
    """optimize in its own process, with ``patch`` (code) applied first: a signal sent at an
    exact point of the run, as a user's kill would land there."""
    code = DRIVER.format(patch=patch)
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True, timeout=300)


SIGTERM_AFTER_FIRST_FILE = """
real_write = storage.OutputDir.write
def write(self, name, data):
    real_write(self, name, data)
    os.kill(os.getpid(), signal.SIGTERM)
storage.OutputDir.write = write
"""


@pytest.mark.slow
def test_sigterm_while_writing_leaves_nothing(tmp_path):
    out = tmp_path / "run"
    proc = driven(SIGTERM_AFTER_FIRST_FILE, "--out", out, "--no-figures", *FAST)
    assert proc.returncode == 143 and proc.stderr == "terminated: nothing written\n", proc.stderr
    assert not out.exists() and hidden(tmp_path) == []


# the signal comes in the middle of the commit: after its first rename or replace
SIGTERM_IN_COMMIT = """
real_move_in, moving = storage.OutputDir._move_in, []
def move_in(self):
    moving.append(True)
    real_move_in(self)
storage.OutputDir._move_in = move_in
def after_first(real):
    def move(src, dst):
        real(src, dst)
        if moving:
            moving.clear()
            os.kill(os.getpid(), signal.SIGTERM)
    return move
os.rename, os.replace = after_first(os.rename), after_first(os.replace)
"""


@pytest.mark.slow
@pytest.mark.parametrize("existing", [False, True])
def test_sigterm_during_the_commit_waits_for_it_to_finish(tmp_path, capsys, existing):
    """A folder is replaced whole or not at all: the signal is held until the last file is
    in, then ends the run (exit 143), saying the folder is complete."""
    out = tmp_path / "run"
    if existing:
        assert cli(optimize, ["--out", out, "--seed", "1", "--no-figures", *FAST], capsys)[0] == 0
    proc = driven(SIGTERM_IN_COMMIT, "--out", out, "--seed", "2", "--force", "--no-figures", *FAST)
    assert proc.returncode == 143 and proc.stderr == f"terminated: {out}/ was complete and is kept\n", proc.stderr
    assert json.loads((out / "best.json").read_text())["seed"] == 2
    assert json.loads((out / "metrics.json").read_text())["seed"] == 2
    assert hidden(out, tmp_path) == []


KILLED_WHILE_STAGING = """
out = storage.OutputDir(sys.argv[1])
out.write("metrics.json", "{}")
os.kill(os.getpid(), signal.SIGKILL)
"""


@pytest.mark.slow
@pytest.mark.parametrize("existing", [False, True])
def test_staging_folders_of_dead_runs_are_cleared_and_live_ones_kept(tmp_path, capsys, existing):
    out = tmp_path / "run"
    if existing:
        out.mkdir()
    where = out if existing else tmp_path  # the staging folder is inside an existing --out, else beside it
    live = storage.OutputDir(out)  # a run still working
    try:
        assert driven(KILLED_WHILE_STAGING, out).returncode == -9
        assert len(hidden(where)) == 2  # the killed run's staging folder is left
        assert cli(optimize, ["--out", out, "--no-figures", *FAST], capsys)[0] == 0
        assert hidden(where) == [live.staging.name] and hidden(tmp_path if existing else out) == []
    finally:
        live.discard()
    assert hidden(out, tmp_path) == []


# --- a folder holds one run: --force replaces it whole, and never a user's files ----------------


def simulate_into(out, schedule_file, capsys, *extra):
    return cli(simulate, ["--schedule", schedule_file, "--out", out, "--no-figures", "--quiet", *extra], capsys)


@pytest.mark.slow
@pytest.mark.parametrize("manifest", [True, False])
def test_force_replaces_a_fuller_run_as_a_whole(tmp_path, capsys, schedule_file, manifest):
    """A plan with figures, then a replay without them: the folder holds the replay alone
    (it held the plan's best.json, convergence.csv and figures beside the replay's metrics).
    Without a manifest (a folder of an older run), the names Aether writes are the run."""
    out = tmp_path / "run"
    assert cli(optimize, ["--out", out, *FAST], capsys)[0] == 0
    assert {"best.json", "convergence.csv", "fig1_convergence.png"} <= set(entries(out))
    if not manifest:
        (out / storage.MANIFEST).unlink()
    status, _, err = simulate_into(out, schedule_file, capsys, "--force")
    assert status == 0, err
    assert entries(out) == [storage.MANIFEST, "days.csv", "metrics.json", "trajectory.csv"]
    assert json.loads((out / storage.MANIFEST).read_text())["files"] == ["days.csv", "metrics.json", "trajectory.csv"]


@pytest.mark.slow
def test_force_is_refused_where_the_folder_also_holds_a_users_files(tmp_path, capsys, schedule_file):
    out = tmp_path / "run"
    assert cli(optimize, ["--out", out, "--no-figures", *FAST], capsys)[0] == 0
    (out / "notes.txt").write_text("mine")
    before = {name: (out / name).read_bytes() for name in entries(out)}
    status, _, err = simulate_into(out, schedule_file, capsys, "--force")
    assert_one_line_error(
        status, err, f"{out}: --force replaces the run in a folder, and this one also holds notes.txt"
    )
    assert {name: (out / name).read_bytes() for name in entries(out)} == before


@pytest.mark.slow
def test_a_folder_with_another_run_needs_force_even_without_a_clash(tmp_path, capsys, schedule_file):
    out = tmp_path / "run"
    assert cli(optimize, ["--out", out, "--no-figures", *FAST], capsys)[0] == 0
    for name in ("metrics.json", "trajectory.csv"):  # what a replay writes: no name in common now
        (out / name).unlink()
    status, _, err = simulate_into(out, schedule_file, capsys)
    assert_one_line_error(status, err, f"{out}: holds another run (best.json, convergence.csv)", "--force")


def test_a_run_goes_beside_a_users_files_and_keeps_them(tmp_path, capsys, schedule_file):
    out = tmp_path / "run"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert simulate_into(out, schedule_file, capsys)[0] == 0
    assert entries(out) == [storage.MANIFEST, "days.csv", "metrics.json", "notes.txt", "trajectory.csv"]
    assert (out / "notes.txt").read_text() == "mine"


def test_a_commit_never_overwrites_a_file_that_is_not_a_runs(tmp_path):
    """The last guard, for a writer whose names the check did not see."""
    (tmp_path / "notes.txt").write_text("mine")
    out = storage.OutputDir(tmp_path)
    out.write("notes.txt", "theirs")
    with pytest.raises(InputError, match="would overwrite notes.txt, which is not a file of an Aether run"):
        out.commit()
    assert entries(tmp_path) == ["notes.txt"] and (tmp_path / "notes.txt").read_text() == "mine"


@pytest.mark.slow
@pytest.mark.parametrize("command", ["optimize", "fly", "validate"])
def test_force_replaces_the_run_its_check_saw_not_one_written_since(
    tmp_path, capsys, monkeypatch, schedule_file, command
):
    """--force over run X; while the command computes, another run replaces X with Y: Y is
    not what --force was given for, so the command fails and Y is kept."""
    import aether_fdm.fly as fly
    import aether_fdm.sixdof.validation as validation

    module = {"optimize": optimize, "fly": fly, "validate": validate}[command]
    where, name = (optimize, "optimize_schedule") if command == "optimize" else (validation, "validate_schedule")
    out = tmp_path / "run"
    argv = racer_argv(module, out, 3, schedule_file) + ["--force"]
    assert cli(optimize, ["--out", out, "--seed", "1", "--no-figures", *FAST], capsys)[0] == 0
    real, rival = getattr(where, name), {}

    def compute_while_a_rival_writes(*args, **kwargs):
        if not rival:  # the rival's own computing (optimize's) is the real one
            rival["status"] = "running"
            rival["status"] = run(optimize.main, ["--out", str(out), "--seed", "2", "--force", "--no-figures", *FAST])
            rival["files"] = contents(out)
        return real(*args, **kwargs)

    monkeypatch.setattr(where, name, compute_while_a_rival_writes)
    status, _, err = cli(module, argv, capsys)
    assert rival["status"] == 0
    assert_one_line_error(status, err, f"{out}: another run wrote into --out while this one worked")
    assert contents(out) == rival["files"] and json.loads((out / "best.json").read_text())["seed"] == 2
    monkeypatch.setattr(where, name, real)
    assert cli(module, argv, capsys)[0] in (0, 4)  # 4: validate's verdict that it does not survive 6-DoF
    assert "best.json" in entries(out) if command == "optimize" else "best.json" not in entries(out)


def test_a_folder_named_like_an_output_is_never_replaced(tmp_path, capsys, schedule_file):
    out = tmp_path / "run"
    (out / "metrics.json").mkdir(parents=True)
    (out / "metrics.json" / "mine.txt").write_text("mine")
    for extra in ((), ("--force",)):
        status, _, err = simulate_into(out, schedule_file, capsys, *extra)
        assert_one_line_error(status, err, f"{out}: would overwrite metrics.json, which is not a file of an Aether run")
    assert entries(out) == ["metrics.json"] and (out / "metrics.json" / "mine.txt").read_text() == "mine"


# ---------------------------------------------------------------------------- physical ranges


@pytest.mark.slow
@pytest.mark.parametrize(
    "section, line, message",
    [
        ("aircraft", 'wing_area = { value = 0.0, unit = "m2" }', "aircraft.wing_area: 0 m2 is outside [0.05, 2000] m2"),
        ("aircraft", 'mass = { value = 1e30, unit = "kg" }', "aircraft.mass: 1e+30 kg is outside [0.1, 10000] kg"),
        ("aircraft", 'wing_area = { value = 1e-12, unit = "m2" }', "aircraft.wing_area: 1e-12 m2 is outside"),
        ("wind", 'base = { value = -1e6, unit = "m/s" }', "wind.base: -1e+06 m/s is outside [-200, 200] m/s"),
        ("aircraft", "aspect_ratio = 0.0", "aircraft.aspect_ratio: 0 is outside [1, 100]"),
        ("aircraft", "oswald_efficiency = 3.0", "aircraft.oswald_efficiency: 3 is outside [0.1, 1]"),
        ("aircraft", 'prop_efficiency = { value = 0.0, unit = "%" }', "aircraft.prop_efficiency: 0 % is outside"),
        ("battery", 'specific_energy = { value = 1e9, unit = "Wh/kg" }', "battery.specific_energy: 1e+09 Wh/kg"),
        ("battery", 'cell_mass = { value = 0.0, unit = "kg" }', "battery.cell_mass: 0 kg is outside"),
        ("station", 'radius = { value = 1e12, unit = "km" }', "station.radius: 1e+12 km is outside [0.01, 10000] km"),
        ("fdm", 'rate = { value = 1e9, unit = "Hz" }', "fdm.rate: 1e+09 Hz is outside [10, 1000] Hz"),
    ],
)
def test_a_scenario_number_outside_its_physical_range_is_one_line_and_nothing_runs(tmp_path, section, line, message):
    path = tmp_path / "hostile.toml"
    path.write_text(f'base = "zephyr-class"\nname = "hostile"\n[{section}]\n{line}\n')
    with pytest.raises(InputError) as err:
        load_scenario(path)
    assert str(err.value) == f"{path}: {message}" or str(err.value).startswith(f"{path}: {message}")
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "aether_fdm.simulate", "--controller", "orbit", "--scenario", str(path),
                        "--out", str(out)], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and message in r.stderr and not out.exists()


def test_every_scenario_number_has_a_physical_range():
    from aether_fdm.io.scenario import BOOL, SCHEMA, TEXT

    for section, keys in SCHEMA.items():
        for key, entry in keys.items():
            if entry[0] in (TEXT, BOOL):
                continue
            assert len(entry) == 4 and entry[2] <= entry[3], f"{section}.{key}"
    for name in shipped_scenarios():  # every shipped scenario lies inside them
        load_scenario(name)
