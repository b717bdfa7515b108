"""Bad inputs across descriptions, records and arguments: every one is refused cleanly.

Each case: exit status 2, one line on stderr that names the field or option and says what is
allowed (``must``), no traceback, no new file anywhere under the test folder. The cases run
in-process through :func:`cmtools.cli.main` (fast); the ones that used to allocate or hang
(10^11 declared samples, 10^12 Hz, 10^5 s, 10^8 sidebands, 5,000-deep nesting) also run as
subprocesses under ``RLIMIT_AS`` = 1 GiB and ``RLIMIT_CPU`` = 10 s, so a regression fails
by the kernel's limit instead of exhausting the machine.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cmtools.cli import main

REPO = Path(__file__).resolve().parents[1]
GOOD_TOML = """
name = "tiny"
[[stages]]
type = "parallel"
gear = 97
pinion = 23
"""


def _toml(tmp, name, text: str | bytes) -> str:
    p = tmp / name
    (p.write_bytes if isinstance(text, bytes) else p.write_text)(text)
    return str(p)


def _record(tmp, name, fs_hz=1000.0, n=2000, *, quantity="acceleration"):
    from cmtools.records import Channel, Record

    t = np.arange(n) / fs_hz
    ch = Channel(f"gear3/{quantity}", np.sin(2 * np.pi * 37.0 * t), quantity,
                 {"acceleration": "m/s^2", "speed": "rpm"}[quantity])
    path = tmp / name
    Record([ch], fs_hz, metadata={"speed_rpm": 1797.0}).save(path)
    return path


def _hdf5_declaring(tmp, name, n_samples: int, declared: int | None = None) -> str:
    """A cmtools HDF5 record whose channel dataset has ``n_samples`` (chunked, never written:
    a few kB on disk) and whose ``n_samples`` attribute says ``declared``."""
    import h5py

    path = _record(tmp, name)
    with h5py.File(path, "r+") as f:
        grp = f["channels"]
        (key,) = list(grp)
        attrs = dict(grp[key].attrs)
        del grp[key]
        ds = grp.create_dataset(key, shape=(n_samples,), dtype="f8", chunks=(min(4096, n_samples),))
        for k, v in attrs.items():
            ds.attrs[k] = v
        f.attrs["n_samples"] = np.int64(n_samples if declared is None else declared)
    return str(path)


def _two_d(tmp, name) -> str:
    import h5py

    path = _record(tmp, name)
    with h5py.File(path, "r+") as f:
        grp = f["channels"]
        (key,) = list(grp)
        attrs = dict(grp[key].attrs)
        del grp[key]
        ds = grp.create_dataset(key, data=np.zeros((1000, 2)))
        for k, v in attrs.items():
            ds.attrs[k] = v
    return str(path)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bad_inputs")
    f = {"tmp": tmp}
    f["latin1"] = _toml(tmp, "latin1.toml", (GOOD_TOML + 'notes = ["Zahnrad Übersetzung"]\n')
                        .encode("latin-1"))
    f["binary"] = _toml(tmp, "binary.toml", bytes(range(256)) * 4)
    f["deep"] = _toml(tmp, "deep.toml", "x = " + "[" * 5000 + "]" * 5000 + "\n")
    f["deep40"] = _toml(tmp, "deep40.toml", GOOD_TOML + "x = " + "[" * 40 + "]" * 40 + "\n")
    f["empty"] = _toml(tmp, "empty.toml", "")
    f["comments"] = _toml(tmp, "comments.toml", "# a drivetrain\n# nothing else\n")
    f["huge_gear"] = _toml(tmp, "huge_gear.toml",
                           GOOD_TOML.replace("gear = 97", "gear = 9223372036854775807"))
    f["pitch"] = _toml(tmp, "pitch.toml", GOOD_TOML + """
[[bearings]]
name = "hss de"
shaft = "shaft1"
rolling_elements = 13
element_diameter_mm = 20.0
pitch_diameter_mm = 1e308
""")
    f["stiff"] = _toml(tmp, "stiff.toml", GOOD_TOML + "mesh_stiffness_n_per_m = 2e30\n")
    f["syntax"] = _toml(tmp, "syntax.toml", "[[stages]\ntype = 'parallel'\n")
    f["unknown_key"] = _toml(tmp, "unknown.toml", GOOD_TOML + "colour = 'red'\n")
    f["pinion0"] = _toml(tmp, "pinion0.toml", GOOD_TOML.replace("pinion = 23", "pinion = 0"))
    f["pinion_str"] = _toml(tmp, "pinion_str.toml",
                            GOOD_TOML.replace("pinion = 23", "pinion = '23'"))
    f["inertia_neg"] = _toml(tmp, "neg.toml", GOOD_TOML + "[rotor]\ninertia_kg_m2 = -5.0\n")
    f["inertia_nan"] = _toml(tmp, "nan.toml", GOOD_TOML + "[rotor]\ninertia_kg_m2 = nan\n")
    f["inertia_inf"] = _toml(tmp, "inf.toml", GOOD_TOML + "[rotor]\ninertia_kg_m2 = inf\n")
    f["big_file"] = _toml(tmp, "big.toml", GOOD_TOML + ("# " + "x" * 78 + "\n") * 14000)
    f["ring"] = _toml(tmp, "ring.toml", """
[[stages]]
type = "planetary"
sun = 21
planet = 37
ring = 150
""")
    f["pressure"] = _toml(tmp, "pressure.toml", GOOD_TOML + "pressure_angle_deg = 60.0\n")
    f["contact"] = _toml(tmp, "contact.toml", GOOD_TOML + "contact_ratio = 50.0\n")
    f["planets"] = _toml(tmp, "planets.toml", """
[[stages]]
type = "planetary"
sun = 21
planet = 37
ring = 95
planets = 1000
""")
    f["speed_toml"] = _toml(tmp, "speed.toml", GOOD_TOML + """
[operating.speed_rpm]
cut_in = 10.0
rated = 1e300
cut_out = 1e301
""")
    # records
    f["h5_huge"] = _hdf5_declaring(tmp, "huge.h5", 10**11)
    f["h5_mismatch"] = _hdf5_declaring(tmp, "mismatch.h5", 2000, declared=5000)
    f["h5_2d"] = _two_d(tmp, "twod.h5")
    f["fs1"] = str(_record(tmp, "fs1.h5", fs_hz=1.0, n=600))
    f["good"] = str(_record(tmp, "good.h5"))
    (tmp / "garbage.h5").write_bytes(os.urandom(4096))
    (tmp / "empty.h5").write_bytes(b"")
    (tmp / "garbage.tdms").write_bytes(b"TDSm" + os.urandom(2000))
    (tmp / "garbage.wav").write_bytes(b"RIFF" + os.urandom(500))
    (tmp / "garbage.mat").write_bytes(os.urandom(700))
    (tmp / "garbage.uff").write_bytes(b"    -1\n  58\n" + b"x" * 300 + b"\n    -1\n")
    (tmp / "text.csv").write_text("time_s,gear3/acceleration\n0,1\n0.001,abc\n0.002,3\n")
    (tmp / "empty.csv").write_text("")
    (tmp / "record.xyz").write_bytes(b"123")
    (tmp / "nat.txt").write_text("not a number\n")
    (tmp / "a_file").write_text("a file")
    (tmp / "a_dir").mkdir()
    (tmp / "a_dir.h5").mkdir()
    (tmp / "foreign" / "T01").mkdir(parents=True)          # a file cmtools did not write
    (tmp / "foreign" / "T01" / "T01_000.h5").write_text("the user's own file")
    return f


def _cases():
    """(id, argv template, expected start of the message after 'error: ')."""
    S = ["simulate", "-d", "srikanth2016", "--duration", "1"]
    I = ["identify", "{good}", "-d", "cwru-rig"]
    R = ["report", "{good}", "-d", "cwru-rig"]
    F = ["frequencies", "-d", "zhang2017-2mw", "--speed", "1790"]
    C = ["campbell", "-d", "zhang2017-2mw"]
    B = ["batch", "{good}", "-d", "cwru-rig"]
    fq = ["frequencies", "--speed", "100", "-d"]
    O = ["oma", "{good}"]
    U = ["runup", "{good}", "-d", "cwru-rig"]
    N = ["indicators", "{good}", "-d", "cwru-rig"]
    L = ["fleet", "-d", "srikanth2016"]
    return [
        # --- descriptions
        ("toml-latin1", fq + ["{latin1}"], "drivetrain latin1.toml: must be UTF-8 text"),
        ("toml-binary", fq + ["{binary}"], "drivetrain binary.toml: must be UTF-8 text"),
        ("toml-nested-5000", fq + ["{deep}"], "drivetrain deep.toml: must nest"),
        ("toml-nested-40", fq + ["{deep40}"], "drivetrain deep40.toml: must nest"),
        ("toml-empty", fq + ["{empty}"], "stages: a description must declare"),
        ("toml-comments-only", fq + ["{comments}"], "stages: a description must declare"),
        ("toml-gear-int64", fq + ["{huge_gear}"], "stages[0].gear: must be a positive integer"),
        ("toml-pitch-1e308", fq + ["{pitch}"], "bearings[0].pitch_diameter_mm: must be at most"),
        ("toml-stiffness-2e30", fq + ["{stiff}"],
         "stages[0].mesh_stiffness_n_per_m: must be at most"),
        ("toml-syntax", fq + ["{syntax}"], "syntax.toml: TOML syntax error"),
        ("toml-unknown-field", fq + ["{unknown_key}"], "stages[0].colour: unknown field"),
        ("toml-pinion-0", fq + ["{pinion0}"], "stages[0].pinion: must be a positive integer"),
        ("toml-pinion-string", fq + ["{pinion_str}"],
         "stages[0].pinion: must be a positive integer"),
        ("toml-inertia-negative", fq + ["{inertia_neg}"], "rotor.inertia_kg_m2: must be positive"),
        ("toml-inertia-nan", fq + ["{inertia_nan}"], "rotor.inertia_kg_m2: must be a finite"),
        ("toml-inertia-inf", fq + ["{inertia_inf}"], "rotor.inertia_kg_m2: must be a finite"),
        ("toml-over-1MiB", fq + ["{big_file}"], "drivetrain: must be a TOML file under"),
        ("toml-ring-does-not-mesh", fq + ["{ring}"], "stages[0].ring: teeth cannot mesh"),
        ("toml-pressure-angle", fq + ["{pressure}"], "stages[0].pressure_angle_deg: must be"),
        ("toml-contact-ratio", fq + ["{contact}"], "stages[0].contact_ratio: must be at most"),
        ("toml-planets-1000", fq + ["{planets}"], "stages[0].planets: must be a positive integer"),
        ("toml-rated-1e300", ["frequencies", "-d", "{speed_toml}"],
         "operating.speed_rpm.rated: must be at most"),
        ("toml-missing-file", fq + ["{tmp}/missing.toml"], "drivetrain: file"),
        ("preset-unknown", fq + ["nope"], "drivetrain: unknown preset"),
        # --- records
        ("h5-declares-1e11-samples", ["identify", "{h5_huge}", "-d", "cwru-rig"],
         "path: must keep the channels of huge.h5"),
        ("h5-n_samples-disagrees", ["identify", "{h5_mismatch}", "-d", "cwru-rig"],
         "n_samples: must equal the length of every channel"),
        ("h5-2d-channel", ["identify", "{h5_2d}", "-d", "cwru-rig"],
         "channels/gear3/acceleration: must be a 1-D dataset"),
        ("report-fs-1hz", ["report", "{fs1}", "-d", "cwru-rig", "-o", "{tmp}/rep_fs1"],
         "fs_hz: must exceed twice the lowest kinematic line"),
        ("h5-random-bytes", ["identify", "{tmp}/garbage.h5", "-d", "cwru-rig"],
         "path: must be a readable HDF5 file"),
        ("h5-empty", ["identify", "{tmp}/empty.h5", "-d", "cwru-rig"], "path: must be"),
        ("tdms-garbage", ["identify", "{tmp}/garbage.tdms", "-d", "cwru-rig"], "path: must be"),
        ("wav-garbage", ["identify", "{tmp}/garbage.wav", "-d", "cwru-rig"], "path: must be"),
        ("mat-garbage", ["identify", "{tmp}/garbage.mat", "-d", "cwru-rig"], "path: must be"),
        ("uff-garbage", ["identify", "{tmp}/garbage.uff", "-d", "cwru-rig"], "path: must"),
        ("csv-text-in-numbers", ["identify", "{tmp}/text.csv", "-d", "cwru-rig"], ""),
        ("csv-empty", ["identify", "{tmp}/empty.csv", "-d", "cwru-rig"], ""),
        ("record-unknown-suffix", ["identify", "{tmp}/record.xyz", "-d", "cwru-rig"],
         "path: must"),
        ("record-missing", ["identify", "{tmp}/none.h5", "-d", "cwru-rig"], "path: must"),
        ("record-channel-unknown", I + ["--channel", "nope/acceleration"], "channel: must be"),
        # --- simulate arguments
        ("simulate-fs-1e12", S[:-2] + ["--fs", "1e12", "-o", "{tmp}/s.h5"], "--fs: must be"),
        ("simulate-duration-1e9", S[:-2] + ["--duration", "1e9", "-o", "{tmp}/s.h5"],
         "--duration: must be"),
        ("simulate-duration-1e5", S[:-2] + ["--duration", "1e5", "-o", "{tmp}/s.h5"],
         "--duration: must keep the record"),
        ("simulate-duration-1e5-yes", S[:-2] + ["--duration", "1e5", "--yes", "-o",
                                                "{tmp}/s.h5"],
         "--duration: must keep the record"),
        ("simulate-duration-0", S[:-2] + ["--duration", "0", "-o", "{tmp}/s.h5"],
         "--duration: must be"),
        ("simulate-duration-nan", S[:-2] + ["--duration", "nan", "-o", "{tmp}/s.h5"],
         "--duration: must be"),
        ("simulate-duration-negative", S[:-2] + ["--duration", "-1", "-o", "{tmp}/s.h5"],
         "--duration: must be"),
        ("simulate-seed-negative", S + ["--seed", "-1", "-o", "{tmp}/s.h5"], "--seed: must be"),
        ("simulate-speed-negative", S + ["--speed", "-5", "-o", "{tmp}/s.h5"],
         "--speed: must be"),
        ("simulate-speed-inf", S + ["--speed", "inf", "-o", "{tmp}/s.h5"], "--speed: must be"),
        ("simulate-wind-set-nan", S + ["--wind-set", "mean_speed_m_s=nan", "-o", "{tmp}/s.h5"],
         "--wind-set: mean_speed_m_s must be a finite number"),
        ("simulate-wind-set-unknown", S + ["--wind-set", "bogus=1", "-o", "{tmp}/s.h5"],
         "--wind-set: must be FIELD=VALUE"),
        ("simulate-output-is-a-folder", S + ["-o", "{tmp}/a_dir.h5"],
         "--output: must be a file, got the existing folder"),
        ("simulate-output-below-a-file", S + ["-o", "{tmp}/a_file/x.h5"],
         "--output: must be below a folder"),
        ("simulate-output-suffix", S + ["-o", "{tmp}/x.csv"], "--output: must end in .h5"),
        ("simulate-description-empty", ["simulate", "-d", "{empty}", "-o", "{tmp}/s.h5"],
         "stages: a description must declare"),
        # --- report / campbell / batch outputs
        ("report-output-is-a-file", R + ["-o", "{tmp}/a_file"],
         "--output: must be a folder, got the existing file"),
        ("report-output-below-a-file", R + ["-o", "{tmp}/a_file/rep"],
         "--output: must be below a folder"),
        ("campbell-output-is-a-file", C + ["-o", "{tmp}/a_file"],
         "--output: must be a folder, got the existing file"),
        ("campbell-output-below-a-file", C + ["-o", "{tmp}/a_file/c"],
         "--output: must be below a folder"),
        ("batch-output-is-a-file", B + ["-o", "{tmp}/a_file"],
         "--output: must be a folder, got the existing file"),
        ("batch-output-below-a-file", B + ["-o", "{tmp}/a_file/b"],
         "--output: must be below a folder"),
        # --- other arguments
        ("frequencies-sidebands-1e8", F + ["--sidebands", "100000000"], "--sidebands: must be"),
        ("frequencies-sidebands-negative", F + ["--sidebands", "-1"], "--sidebands: must be"),
        ("frequencies-speed-inf", ["frequencies", "-d", "zhang2017-2mw", "--speed", "1e400"],
         "--speed: speeds must be non-negative"),
        ("frequencies-speed-nan", ["frequencies", "-d", "zhang2017-2mw", "--speed", "nan"],
         "--speed: speeds must be non-negative"),
        ("frequencies-kinds-unknown", F + ["--kinds", "bogus"], "kinds: must"),
        ("identify-max-peaks-negative", I + ["--max-peaks", "-1"], "--max-peaks: must be"),
        ("identify-threshold-7", I + ["--threshold", "7"], "--threshold: must be"),
        ("identify-min-snr-0", I + ["--min-snr", "0"], "--min-snr: must be"),
        ("identify-speed-tolerance-5", I + ["--speed-tolerance", "5"],
         "--speed-tolerance: must be"),
        ("identify-fs-negative", I + ["--fs", "-3"], "--fs: must be"),
        ("report-confidence-2", R + ["--confidence-threshold", "2", "-o", "{tmp}/rep2"],
         "--confidence-threshold: must be"),
        ("report-fs-0", R + ["--fs", "0", "-o", "{tmp}/rep3"], "--fs: must be"),
        ("report-jobs-0", R + ["--jobs", "0", "-o", "{tmp}/rep4"], "--jobs: must be"),
        ("report-natural-frequencies-text", R + ["--natural-frequencies", "{tmp}/nat.txt", "-o",
                                                 "{tmp}/rep4"], "--natural-frequencies"),
        ("batch-workers-0", B + ["--workers", "0", "-o", "{tmp}/b0"], "--workers: must be"),
        ("batch-no-inputs", ["batch", "{tmp}/nothing*.h5", "-d", "cwru-rig", "-o", "{tmp}/b1"],
         "inputs: must name"),
        ("campbell-strain-threshold-3", C + ["--strain-threshold", "3", "-o", "{tmp}/c1"],
         "--strain-threshold: must be"),
        ("campbell-sidebands-1e8", C + ["--kinds", "mesh,sideband", "--sidebands", "100000000",
                                        "-o", "{tmp}/c2"], "--sidebands: must be"),
        ("campbell-speed-range-bogus", C + ["--speed-range", "fast", "-o", "{tmp}/c3"],
         "--speed-range"),
        ("campbell-margin-bogus", C + ["--margin", "lots", "-o", "{tmp}/c4"], "--margin"),
        ("modes-kh-nan", ["modes", "--model", "seed000", "--kh", "nan"], "--kh: must be"),
        ("demo-duration-1e6", ["demo", "--duration", "1e6", "-o", "{tmp}/demo"],
         "--duration: must be"),
        # --- oma / runup / indicators / fleet: options and outputs before the record is read
        ("oma-output-is-a-file", O + ["-o", "{tmp}/a_file"],
         "--output: must be a folder, got the existing file"),
        ("oma-max-order-1", O + ["--max-order", "1"], "--max-order: must be an integer"),
        ("oma-band-reversed", O + ["--band", "60:1"], "--band HI: must be"),
        ("oma-band-text", O + ["--band", "low:high"], "--band: must be LOW:HIGH"),
        ("oma-fs-negative", ["oma", "{tmp}/record.xyz", "--fs", "-3"], "--fs: must be"),
        ("runup-output-below-a-file", U + ["-o", "{tmp}/a_file/r"],
         "--output: must be below a folder"),
        ("runup-window-0", U + ["--window", "0", "-o", "{tmp}/r1"], "--window: must be"),
        ("runup-pulses-per-rev-0", U + ["--pulses-per-rev", "0", "-o", "{tmp}/r2"],
         "--pulses-per-rev: must be an integer"),
        ("runup-band-nan", U + ["--band", "nan:100", "-o", "{tmp}/r3"], "--band LO: must be"),
        ("indicators-speed-negative", N + ["--speed", "-5"], "--speed: must be"),
        ("indicators-fs-nan", ["indicators", "{tmp}/record.xyz", "--fs", "nan"],
         "--fs: must be"),
        ("indicators-channel-empty", N + ["--channel", " "], "--channel: must be a non-empty"),
        ("fleet-output-is-a-file", L + ["-o", "{tmp}/a_file"],
         "--output: must be a folder, got the existing file"),
        ("fleet-turbines-0", L + ["--turbines", "0", "-o", "{tmp}/f1"],
         "--turbines: must be an integer"),
        ("fleet-duration-nan", L + ["--duration", "nan", "-o", "{tmp}/f2"],
         "--duration: must be"),
        ("fleet-interval-negative", L + ["--interval-h", "-1", "-o", "{tmp}/f3"],
         "--interval-h: must be"),
        ("fleet-start-no-zone", L + ["--start", "2026-01-01T00:00:00", "-o", "{tmp}/f4"],
         "--start: must be an ISO 8601 time"),
        ("fleet-fault-unknown-turbine", L + ["--fault", "T09=outer_race:gear3", "-o",
                                             "{tmp}/f5"], "--fault: must name a turbine"),
        ("fleet-would-overwrite-foreign-file", L + ["--turbines", "1", "-o", "{tmp}/foreign"],
         "--output: must not hold files cmtools did not write"),
    ]


CASES = _cases()


def _tree(root: Path) -> set:
    return {(str(p.relative_to(root)), p.stat().st_size if p.is_file() else -1)
            for p in root.rglob("*")}


def _argv(template, files):
    return [a.format(**{k: v for k, v in files.items()}) for a in template]


def _check_line(stderr: str, command: str, start: str) -> None:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    line = lines[0]
    assert "Traceback" not in stderr
    prefix = f"cmtools {command}: error: "
    assert line.startswith(prefix), line
    msg = line[len(prefix):]
    assert msg.startswith(start), (msg, start)
    field, sep, rest = msg.partition(": ")
    assert sep and field, msg                       # names the field or option first
    assert ("must" in rest or "required" in rest or "unknown" in rest or "error" in rest
            or "not found" in rest or "cannot" in rest), msg      # says what is allowed


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_refused_cleanly(case, files, capsys, monkeypatch):
    name, template, start = case
    tmp = files["tmp"]
    monkeypatch.chdir(tmp)
    before = _tree(tmp)
    status = main(_argv(template, files))
    err = capsys.readouterr().err
    assert status == 2, err
    _check_line(err, template[0], start)
    assert _tree(tmp) == before, "a file was created or changed"


def test_at_least_60_cases_cover_the_issue():
    ids = {c[0] for c in CASES}
    assert len(ids) == len(CASES) >= 60
    issue = {"toml-latin1", "toml-binary", "toml-nested-5000", "h5-declares-1e11-samples",
             "simulate-fs-1e12", "simulate-duration-1e9", "simulate-output-is-a-folder",
             "simulate-output-below-a-file", "report-output-is-a-file",
             "report-output-below-a-file", "campbell-output-is-a-file",
             "batch-output-below-a-file", "simulate-duration-1e5",
             "frequencies-sidebands-1e8", "toml-empty", "toml-comments-only",
             "toml-gear-int64", "toml-pitch-1e308", "toml-stiffness-2e30", "report-fs-1hz",
             "h5-n_samples-disagrees", "identify-max-peaks-negative", "identify-threshold-7",
             "tdms-garbage"}
    assert issue <= ids


# Cases that used to allocate without bound or hang: again as subprocesses under kernel
# limits (1 GiB address space, 10 s of CPU); the kernel stops a regression.
LIMITED = ["toml-nested-5000", "h5-declares-1e11-samples", "simulate-fs-1e12",
           "simulate-duration-1e5", "frequencies-sidebands-1e8",
           "tdms-garbage"]     # its library's log lines go to the real stderr, seen only here


def _limits():
    import resource

    gib = 1024**3
    resource.setrlimit(resource.RLIMIT_AS, (gib, gib))
    resource.setrlimit(resource.RLIMIT_CPU, (10, 10))


@pytest.mark.parametrize("name", LIMITED)
def test_bad_input_within_1gib_and_10s_cpu(name, files):
    case = next(c for c in CASES if c[0] == name)
    _, template, start = case
    tmp = files["tmp"]
    before = _tree(tmp)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1",
               NUMBA_NUM_THREADS="1", MPLBACKEND="Agg",
               PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    res = subprocess.run([sys.executable, "-m", "cmtools", *_argv(template, files)],
                         capture_output=True, text=True, cwd=tmp, env=env, preexec_fn=_limits,
                         timeout=120)
    assert res.returncode == 2, res.stderr[-2000:]
    _check_line(res.stderr, template[0], start)
    assert _tree(tmp) == before
