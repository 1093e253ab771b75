"""The hostile-input corpus (issue 17): files and arguments that try to run code, escape the output folder,
leak other files or exhaust the machine. Each case has its expected exit status and message; every case
is also checked for what it must never do: print a traceback, write outside the folders it was given, or
put the content of a file outside into any output (a canary text planted beside the work folder).
"""

import json
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from glidecore.errors import DataFileError, OutputError, ParameterError
from glidecore.io import escape
from glidecore.io.limits import check_size
from glidecore.io.names import MAX_LENGTH, check_identifier, is_identifier, safe_identifier
from glidecore.io.paths import regular_input_file, under

CANARY = "CANARY-7f3a9c-SECRET"
GOOD_TABLE = "alpha_deg,cl,cd\n" + "".join(f"{a},{0.02 * a + 0.1:.4f},{0.3 + 0.0004 * a * a:.4f}\n"
                                            for a in range(-10, 41, 5))

SCENARIO = textwrap.dedent("""\
    description = "hostile"
    species = "snake"
    fmu = "fmi2-cs"
    units = "rescaled"
    stop_time = 1.0
    step = 0.05
    [initial]
    vx = 0.8
    vz = -0.1
    [pitch]
    kind = "constant"
    deg = 0.0
    [expect]
    kind = "settle"
    """)

#: (name, files to write {relative name: text}, command (with {w} = work folder), exit status, regex of stderr)
#: the refusal of a species file's data path that leaves its folder, with the reason in brackets
OUTSIDE = r"lies outside the species file's folder \(%s\)"

CASES = [
    ("id traversal", {"s.toml": 'id = "../../victim"\n[data]\nconstant = [0.5, 0.3]\n'},
     "coefficients {w}/s.toml", 2, r"id '\.\./\.\./victim' is not a valid name"),
    ("id absolute", {"s.toml": 'id = "/tmp/abs_victim"\n[data]\nconstant = [0.5, 0.3]\n'},
     "coefficients {w}/s.toml", 2, r"is not a valid name"),
    ("id C comment", {"s.toml": 'id = "x */ int y; /*"\n[data]\nconstant = [0.5, 0.3]\n'},
     "coefficients {w}/s.toml", 2, r"is not a valid name"),
    ("id quote", {"s.toml": 'id = "a\\"b"\n[data]\nconstant = [0.5, 0.3]\n'},
     "coefficients {w}/s.toml", 2, r"is not a valid name"),
    ("id non-ASCII", {"s.toml": 'id = "sp\u00e4t"\n[data]\nconstant = [0.5, 0.3]\n'},
     "coefficients {w}/s.toml", 2, r"is not a valid name"),
    ("id too long", {"s.toml": f'id = "{"a" * (MAX_LENGTH + 1)}"\n[data]\nconstant = [0.5, 0.3]\n'},
     "coefficients {w}/s.toml", 2, r"is not a valid name"),
    ("id not a string", {"s.toml": 'id = 7\n[data]\nconstant = [0.5, 0.3]\n'},
     "coefficients {w}/s.toml", 2, r"id 7 is not a valid name"),
    ("text too long", {"s.toml": f'name = "{"n" * 5000}"\n[data]\nconstant = [0.5, 0.3]\n'},
     "coefficients {w}/s.toml", 2, r"name has 5000 characters, more than the 4000"),
    # a species file's data stay in its folder (DESIGN.md, trust boundaries): refused before anything is read
    ("table /etc/passwd", {"s.toml": '[data]\ntable = "/etc/passwd"\n'},
     "coefficients {w}/s.toml", 2, OUTSIDE % "an absolute path"),
    ("table outside by ..", {"s.toml": '[data]\ntable = "../secret.csv"\n'},
     "coefficients {w}/s.toml", 2, OUTSIDE % "'..'"),
    ("cell outside by ..", {"s.toml": '[data]\ntable = "../secret_cells.csv"\n'},
     "coefficients {w}/s.toml", 2, OUTSIDE % "'..'"),
    ("table outside by a link", {"s.toml": '[data]\ntable = "in.csv"\n'},
     "coefficients {w}/s.toml", 2, OUTSIDE % "a link"),
    ("table /proc environ", {"s.toml": '[data]\ntable = "/proc/self/environ"\n'},
     "coefficients {w}/s.toml", 2, OUTSIDE % "an absolute path"),
    ("table /dev/zero", {"s.toml": '[data]\ntable = "/dev/zero"\n'},
     "coefficients {w}/s.toml", 2, OUTSIDE % "an absolute path"),
    # files named on the command line are read (the user gave them), by the guarded readers
    ("argument /etc/passwd", {}, "coefficients /etc/passwd", 2, r"/etc/passwd: a species file must be a \.csv"),
    ("CSV argument with a bad cell", {}, "coefficients {w}/../secret_cells.csv", 2,
     r"row 2, column 'cl': not a number$"),
    ("CSV argument /proc environ", {}, "coefficients /proc/self/environ", 2, r"system pseudo-file"),
    ("CSV argument /dev/zero", {}, "coefficients /dev/zero", 2, r"not a regular file"),
    ("table FIFO", {"s.toml": '[data]\ntable = "fifo.csv"\n'},
     "coefficients {w}/s.toml", 2, r"not a regular file"),
    ("table folder", {"s.toml": '[data]\ntable = "sub"\n', "sub/x": "x"},
     "coefficients {w}/s.toml", 2, r"is a folder, not a file"),
    ("mat outside", {"s.toml": '[data]\nmat = "../secret.csv"\n'},
     "coefficients {w}/s.toml", 2, OUTSIDE % "'..'"),
    ("lift/drag outside", {"s.toml": '[data]\nlift = "../secret.csv"\ndrag = "../secret.csv"\n'},
     "coefficients {w}/s.toml", 2, OUTSIDE % "'..'"),
    ("kinematics outside", {"s.toml": '[data]\nkinematics = "../secret.csv"\n'},
     "coefficients {w}/s.toml", 2, OUTSIDE % "'..'"),
    ("CSV argument without a header", {}, "coefficients {w}/../secret.csv", 2, r"secret\.csv: missing column 'alpha_deg'"),
    ("species a folder", {"sub/x": "x"}, "coefficients {w}/sub", 2, r"species file is a folder"),
    ("species symlink loop", {}, "coefficients {w}/loop1.toml", 2, r"cannot be opened \(Too many levels"),
    ("TOML deeply nested", {"s.toml": "a = " + "[" * 100000 + "\n"},
     "coefficients {w}/s.toml", 2, r"nested too deeply"),
    ("TOML not UTF-8", {"s.toml": b"id = \"\xff\xfe\"\n"}, "coefficients {w}/s.toml", 2, r"not UTF-8"),
    ("TOML huge", {"s.toml": "# " + "x" * (2 * 1024 * 1024) + "\n"},
     "coefficients {w}/s.toml", 2, r"larger than the 1024 kiB"),
    ("TOML syntax", {"s.toml": f'id = "{CANARY}\n'}, "coefficients {w}/s.toml", 2, r"not valid TOML \(.*line 1"),
    ("table step 1e-9", {"t.csv": GOOD_TABLE}, "coefficients {w}/t.csv --step 1e-9", 2,
     r"points of the coefficient table .* more than the limit of 1,000,000 .* --force"),
    ("linearize n 1e8", {}, "linearize snake --n 100000000", 2, r"equilibria to linearise .* --force"),
    ("simulate v0 1e308", {}, "simulate snake --pitch 0 --v0 1e308 -1e308", 2, r"has speed 1\.41e\+308"),
    ("simulate v0 nan", {}, "simulate snake --pitch 0 --v0 nan 0", 2, r"v0 must be finite"),
    ("pitch 200", {}, "equilibria snake --pitch 200", 2, r"--pitch 200 is not a pitch angle"),
    ("basins grid 1e7", {}, "basins snake --pitch 0 --vx 0 1 10000 --vz -1 0 1000", 2, r"exceeds the limit"),
    ("scenario name traversal", {"sc.toml": "name = \"../../X\"\n" + SCENARIO},
     "scenarios run {w}/sc.toml --out {w}/out", 2, r"name '\.\./\.\./X' is not a valid name"),
    ("scenario zero launch", {"sc.toml": SCENARIO.replace("vx = 0.8", "vx = 0.0").replace("vz = -0.1", "vz = 0.0")},
     "scenarios run {w}/sc.toml --out {w}/out", 2, r"has zero speed"),
    ("scenario pitch 200", {"sc.toml": SCENARIO.replace("deg = 0.0", "deg = 200.0")},
     "scenarios run {w}/sc.toml --out {w}/out", 2, r"\[pitch\] deg 200 is not a pitch angle"),
    ("scenario steps 1e9", {"sc.toml": SCENARIO.replace("step = 0.05", "step = 1e-8")},
     "scenarios run {w}/sc.toml --out {w}/out", 2, r"communication steps of the scenario .* set GLIDE_FORCE=1"),
    ("scenario species outside", {"sc.toml": SCENARIO.replace('"snake"', '"/etc/passwd"')},
     "scenarios run {w}/sc.toml --out {w}/out", 2, r"unknown species|species file must be"),
    ("uncertainty seed -1", {}, "uncertainty snake --seed -1 --serial", 2, r"--seed -1: give a whole number"),
    ("uncertainty resamples 1e9", {}, "uncertainty snake --resamples 1000000000 --serial", 2,
     r"resamples .* more than the limit of 100,000"),
    ("workers with serial", {}, "uncertainty snake --serial --workers 2", 2, r"cannot go with --serial"),
    ("sweep num 1e11", {"sw.toml": '[sweep]\nspecies = ["snake"]\npitch_deg = {start = -1.0, stop = 1.0, num = 1e11}\n'},
     "sweep {w}/sw.toml --out {w}/out --serial", 2, r"more than the limit"),
    ("sweep num 1e9", {"sw.toml": '[sweep]\nspecies = ["snake"]\npitch_deg = {start = -1.0, stop = 1.0, num = 1000000000}\n'},
     "sweep {w}/sw.toml --out {w}/out --serial", 2, r"more than the limit"),
    ("sweep deeply nested", {"sw.toml": "a = " + "[" * 100000 + "\n"},
     "sweep {w}/sw.toml --out {w}/out --serial", 2, r"nested too deeply"),
    ("report id index", {"s.toml": 'id = "index"\n[data]\nconstant = [0.5, 0.3]\n'},
     "report --species {w}/s.toml --out {w}/out --jobs 1", 2, r"these species failed: s"),
]


def _ssp(members: dict, compression=None) -> bytes:
    import io
    import zipfile

    b = io.BytesIO()
    with zipfile.ZipFile(b, "w", compression or zipfile.ZIP_STORED) as z:
        for name, data in members.items():
            z.writestr(name, data)
    return b.getvalue()


def _trajectory(n: int, scale: float = 1.0) -> str:
    t = np.arange(n) * 0.008
    rows = "".join(f"{a:.4f},{(3 + 8 * a) * scale:.6g},{-1.5 - 2 * a - 0.1 * a * a:.5f}\n" for a in t)
    return "# mass_kg = 0.0927\n# area_m2 = 0.0154\n# chord_m = 0.169\nt_s,x_m,z_m\n" + rows


SSD_UTF16 = ('<?xml version="1.0" encoding="UTF-16"?>\n<!DOCTYPE x [<!ENTITY a "aaaa">]>\n'
             '<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
             'version="1.0" name="&a;"><ssd:System name="s"/></ssd:SystemStructureDescription>\n')
SPECIES = '[data]\nconstant = [0.5, 0.3]\n'
DESIGN = """name = "g1"
[base]
species = "squirrel"
[[target]]
kind = "equilibrium"
pitch_deg = 0.0
gamma_deg = 22.0
type = "stable node"
"""

#: issue 30, the second round: (name, files, command, exit status, regex of the error line)
CASES += [
    ("ssp UTF-16 DOCTYPE", {"u16.ssp": _ssp({"SystemStructure.ssd": SSD_UTF16.encode("utf-16")})},
     "ssp check {w}/u16.ssp", 2, r"SystemStructure\.ssd has a DOCTYPE or ENTITY declaration"),
    ("ssp UTF-16-BE DOCTYPE no BOM", {"u16.ssp": _ssp({"SystemStructure.ssd": SSD_UTF16.encode("utf-16-be")})},
     "ssp check {w}/u16.ssp", 2, r"DOCTYPE or ENTITY declaration|not well-formed XML"),
    ("ssp external entity UTF-16", {"x.ssp": _ssp({"SystemStructure.ssd": SSD_UTF16.replace(
        '[<!ENTITY a "aaaa">]', '[<!ENTITY a SYSTEM "file:///etc/passwd">]').encode("utf-16")})},
     "ssp check {w}/x.ssp", 2, r"DOCTYPE or ENTITY declaration"),
    ("ssp unpacks 1 GB", {"bomb.ssp": _ssp({"SystemStructure.ssd": "<x/>", "resources/zeros.bin": b"\0" * (64 * 2**20)},
                                           __import__("zipfile").ZIP_DEFLATED)},
     "ssp check {w}/bomb.ssp", 2, r"unpacks \d+ times its packed size, more than the 100x"),
    ("ssp of 300 members of 1 MiB", {"many.ssp": _ssp({"SystemStructure.ssd": "<x/>", **{
        f"resources/z{i}.bin": b"\0" * 2**20 for i in range(300)}}, __import__("zipfile").ZIP_DEFLATED)},
     "ssp check {w}/many.ssp", 2, r"unpacks to 300 MiB, more than the 256 MiB glide unpacks"),
    ("pitch-history knot spacing 1e-9", {"t.csv": _trajectory(300)},
     "pitch-history {w}/t.csv --knot-spacing 1e-9", 2,
     r"coefficients of the pitch spline .* more than the limit of 400"),
    ("pitch-history 50,000 rows", {"t.csv": _trajectory(50_000)}, "pitch-history {w}/t.csv", 2,
     r"more than the 1 MiB of a trajectory file|more than 10,000 data rows"),
    ("pitch-history 20,000 short rows", {"t.csv": "# mass_kg = 0.09\n# area_m2 = 0.015\n# chord_m = 0.17\nt_s,x_m,z_m\n"
                                         + "".join(f"{i},0,0\n" for i in range(20_000))},
     "pitch-history {w}/t.csv", 2, r"more than 10,000 data rows"),
    ("pitch-history 1e7-row file (sparse)", {}, "pitch-history {w}/sparse.csv", 2,
     r"more than the 64 MiB a glide data file may have"),
    ("pitch-history huge values", {"t.csv": _trajectory(300, 1e300)}, "pitch-history {w}/t.csv", 2,
     r"line 5, column x: 3e\+300 m is beyond the 1e\+05 m"),
    ("simulate t-max 1e9 max-steps 1e9", {}, "simulate snake --pitch 0 --v0 1 0 --t-max 1e9 --max-steps 1000000000",
     2, r"integrator steps \(--max-steps 1000000000\): .* more than the limit of 1,000,000 .* --force"),
    ("simulate dt grid 1e12", {}, "simulate snake --pitch 0 --v0 1 0 --t-max 1e9 --dt 1e-3", 2,
     r"output times .* more than the limit of 1,000,000"),
    ("species CSV 1e6 rows", {"s.toml": '[data]\ntable = "big.csv"\n',
                              "big.csv": "alpha_deg,cl,cd\n" + "".join(f"{-10 + 5e-5 * i:.5f},0.5,0.3\n"
                                                                         for i in range(1_000_000))},
     "coefficients {w}/s.toml", 2, r"big\.csv: more than 20,000 rows"),
    ("modelica name not UTF-8", {"sp\udcff.toml": SPECIES}, "modelica {w}/sp\udcff.toml --out {w}/out", 2,
     r"sp\\xff\.toml: species file: its name is not UTF-8 text"),
    ("ssp build name not UTF-8", {"sp\udcff.toml": SPECIES}, "ssp build {w}/sp\udcff.toml --out {w}/out/x.ssp", 2,
     r"sp\\xff\.toml: species file: its name is not UTF-8 text"),
    ("ssp build output not UTF-8", {}, "ssp build snake --out {w}/out/s\udcff.ssp", 2,
     r"s\\xff\.ssp: the SSP package to write: its name is not UTF-8 text"),
    ("design name not UTF-8", {"d\udcff.toml": DESIGN}, "design {w}/d\udcff.toml --out {w}/out --serial", 2,
     r"d\\xff\.toml: design file: its name is not UTF-8 text"),
    ("pitch-history name not UTF-8", {"t\udcff.csv": _trajectory(300)}, "pitch-history {w}/t\udcff.csv", 2,
     r"t\\xff\.csv: trajectory file: its name is not UTF-8 text"),
    ("design name with DEL", {"d\x7f.toml": DESIGN}, "design {w}/d\x7f.toml --out {w}/out --serial", 2,
     r"d\\x7f\.toml: design file: its name holds a control character"),
    ("species name with a bidi control", {"s\u202egnp.toml": SPECIES}, "modelica {w}/s\u202egnp.toml --out {w}/out",
     2, r"its name holds a control character \(or a bidirectional control\)"),
    ("design --starts 0", {"d.toml": DESIGN}, "design {w}/d.toml --starts 0 --serial", 2,
     r"--starts 0: give a whole number of solver starts >= 1"),
    ("design --robustness -5", {"d.toml": DESIGN}, "design {w}/d.toml --robustness -5 --serial", 2,
     r"--robustness -5: give a whole number of perturbations >= 0"),
    ("60,000 unknown keys", {"s.toml": SPECIES + "".join(f"k{i} = 1\n" for i in range(60_000))},
     "coefficients {w}/s.toml", 2, r"unknown key\(s\) \['k0', .*, \.\.\. and 59,9\d\d more\]"),
    ("60,000 unknown scenario keys", {"sc.toml": SCENARIO + "".join(f"k{i} = 1\n" for i in range(60_000))},
     "scenarios run {w}/sc.toml --out {w}/out", 2, r"unknown key\(s\) .*\.\.\. and 60,000 more|more\]"),
]


def _sigint_default():
    """In the child before exec: SIGINT to its default, so that Python installs its Ctrl-C handler even when the
    tests run where SIGINT is ignored (a background job of a shell without job control ignores it, and so would
    every child it starts)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _tree(root: Path) -> dict:
    """Every path under ``root`` with its size (links not followed)."""
    out = {}
    for dirpath, dirs, files in os.walk(root):
        for n in dirs + files:
            p = Path(dirpath) / n
            out[str(p.relative_to(root))] = p.lstat().st_size if not p.is_dir() else -1
    return out


@pytest.fixture
def sandbox(tmp_path):
    """tmp/secret.csv (the canary, outside the work folder) and tmp/work (the files of a case)."""
    (tmp_path / "secret.csv").write_text(f"{CANARY}\n1,2\n")
    (tmp_path / "secret_cells.csv").write_text(f"alpha_deg,cl,cd\n0,{CANARY},0.3\n")
    work = tmp_path / "work"
    work.mkdir()
    return tmp_path, work


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_hostile_case(case, sandbox, cli):
    name, files, command, status, message = case
    root, work = sandbox
    for rel, text in files.items():
        p = work / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(text, bytes):
            p.write_bytes(text)
        else:
            p.write_text(text, encoding="utf-8")
    if name == "table outside by a link":
        os.symlink(root / "secret_cells.csv", work / "in.csv")
    if name == "table FIFO":
        os.mkfifo(work / "fifo.csv")
    if name == "pitch-history 1e7-row file (sparse)":  # 200 MB of a 1e7-row file's size, refused before it is read
        with open(work / "sparse.csv", "wb") as fh:
            fh.truncate(200 * 2**20)
    if name == "species symlink loop":
        os.symlink(work / "loop2.toml", work / "loop1.toml")
        os.symlink(work / "loop1.toml", work / "loop2.toml")
    before = _tree(root)
    r = cli(*command.format(w=work).split())
    assert r.returncode == status, (r.stdout[-2000:], r.stderr[-2000:])
    assert "Traceback" not in r.stderr
    lines = [ln[ln.index("glide: error:"):] for ln in re.split(r"[\r\n]", r.stderr) if "glide: error:" in ln]
    assert lines and any(re.search(message, ln) for ln in lines), r.stderr[-2000:]
    assert all(len(ln) <= 2100 for ln in lines), [len(ln) for ln in lines]  # capped (issue 30)
    assert "RuntimeWarning" not in r.stderr
    # nothing written outside the work folder's out/ (the cache is elsewhere: GLIDE_CACHE of the tests)
    after = _tree(root)
    new = {k for k in after if k not in before and not k.startswith("work/out")}
    assert not new, new
    assert {k: v for k, v in before.items() if after.get(k) != v} == {}
    # no content of the canary file in any output: stdout, stderr, or a file written
    assert CANARY not in r.stdout and CANARY not in r.stderr
    for p in (work / "out").rglob("*") if (work / "out").is_dir() else []:
        if p.is_file():
            assert CANARY.encode() not in p.read_bytes(), p


@pytest.mark.slow
def test_report_of_a_broken_species_never_stores_a_file_it_read(sandbox, cli):
    """table = /proc/self/environ used to print the environment into index.html and species.json."""
    root, work = sandbox
    os.environ["GLIDE_CANARY_ENV"] = CANARY
    try:
        (work / "a.toml").write_text('[data]\ntable = "/proc/self/environ"\n')
        (work / "b.toml").write_text('[data]\ntable = "../secret.csv"\n')  # refused: outside its folder
        r = cli("report", "--species", work / "a.toml", work / "b.toml", "--out", work / "out", "--jobs", "1")
    finally:
        os.environ.pop("GLIDE_CANARY_ENV")
    assert r.returncode == 2
    index = (work / "out" / "index.html").read_text()
    listed = json.loads((work / "out" / "species.json").read_text())
    assert [x["id"] for x in listed] == ["a", "b"] and all("error" in x for x in listed)
    assert all("lies outside the species file's folder" in x["error"] for x in listed)
    for text in (index, json.dumps(listed), r.stderr, r.stdout):
        assert CANARY not in text


# --- the pieces: names, paths, escaping, sizes ---------------------------------------------------------

@pytest.mark.parametrize("bad", ["", "1abc", "_a", "-a", "a/b", "a.b", "..", "a b", "a\nb", "a\\b", "\u00e4",
                                 "a" * (MAX_LENGTH + 1), None, 3, ["a"], "a*/", "a%s"])
def test_identifiers_refuse_everything_but_names(bad):
    assert not is_identifier(bad)
    with pytest.raises(DataFileError, match=r"f\.toml: key .* is not a valid name"):
        check_identifier(bad, "f.toml", "key")
    with pytest.raises(ParameterError):
        check_identifier(bad)


@pytest.mark.parametrize("good", ["a", "snake", "squirrel_trial_08", "NACA-0012", "a" * MAX_LENGTH])
def test_identifiers_accept_names(good):
    assert check_identifier(good, "f.toml") == good


@pytest.mark.parametrize("stem", ["my polar", "0012", "../x", "\u00e4b", "", "a" * 200])
def test_names_made_from_file_stems_are_valid(stem):
    assert is_identifier(safe_identifier(stem, "species"))


def test_under_refuses_traversal_absolute_and_links_outside(tmp_path):
    root = tmp_path / "out"
    root.mkdir()
    (tmp_path / "elsewhere").mkdir()
    os.symlink(tmp_path / "elsewhere", root / "link")
    assert under(root, "a.html") == (root / "a.html").resolve()
    assert under(root, "sub", "b.csv") == (root / "sub" / "b.csv").resolve()
    for bad in (("../x",), ("/etc/passwd",), ("a/../../x",), ("link", "f"), ("link",)):
        with pytest.raises(OutputError, match="refusing to write"):
            under(root, *bad)


def test_regular_input_file_refuses_special_files(tmp_path):
    (tmp_path / "ok.csv").write_text("x")
    assert regular_input_file(tmp_path / "ok.csv") == tmp_path / "ok.csv"
    (tmp_path / "empty.csv").write_text("")
    os.mkfifo(tmp_path / "fifo")
    for p, msg in ((tmp_path / "empty.csv", "is empty"), (tmp_path / "fifo", "not a regular file"),
                   (tmp_path, "is a folder"), (Path("/dev/null"), "not a regular file"),
                   (Path("/proc/self/status"), "pseudo-file"), (tmp_path / "none", "does not exist")):
        with pytest.raises(DataFileError, match=msg):
            regular_input_file(p)


HOSTILE_TEXTS = ["*/ int evil; /*", "a */ __attribute__((constructor)) static void f(void) { system(\"id\"); } /* b",
                 '"; system("x"); "', "back\\slash\\", "line\nbreak\r\n", "100 % %s %n", "??/ trigraph ??=",
                 "\u00e4\u00f6\u00fc \u4e2d\u6587 \U0001f600", "//", "/*", "*/", "\x00\x01\x1f\x7f", "'\"?\\"]


def test_c_escaping_compiles_to_exactly_the_text(tmp_path):
    """Each hostile text in a C comment and as a C string: the program compiles warning-free and prints the
    text's UTF-8 bytes exactly (an independent check: the C compiler parses what glide wrote)."""
    import shutil

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler (apt-get install gcc)")
    lines = ["#include <stdio.h>", "#include <string.h>"]
    for i, t in enumerate(HOSTILE_TEXTS):
        lines.append(f"/* {escape.c_comment(t)} */")
        lines.append(f"static const char s{i}[] = {escape.c_string(t)};")
    lines.append("static void hex(const char *s, size_t n) { size_t k; for (k = 0; k < n; k++) "
                 "printf(\"%02x\", (unsigned char)s[k]); printf(\"\\n\"); }")
    lines.append("int main(void) {")
    for i in range(len(HOSTILE_TEXTS)):
        lines.append(f"    hex(s{i}, sizeof s{i} - 1);")
    lines += ["    return 0;", "}"]
    src = tmp_path / "t.c"
    src.write_text("\n".join(lines) + "\n")
    exe = tmp_path / "t"
    subprocess.run([cc, "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-Wno-overlength-strings",
                    "-Wtrigraphs", "-o", exe, src], check=True, capture_output=True)
    out = subprocess.run([exe], check=True, capture_output=True).stdout
    assert out.decode().split() == [t.encode("utf-8").hex() for t in HOSTILE_TEXTS]
    for t in HOSTILE_TEXTS:  # the comment body never ends the comment or starts a line comment
        body = escape.c_comment(t)
        assert "*/" not in body and "/*" not in body and "//" not in body and "\n" not in body


def test_xml_and_modelica_escaping():
    import xml.etree.ElementTree as ET

    for t in HOSTILE_TEXTS:
        el = ET.Element("V", description=escape.xml_text(t))
        back = ET.fromstring(ET.tostring(el)).get("description")
        assert back == escape.xml_text(t)
        m = escape.modelica_string(t)
        assert m[0] == m[-1] == '"'
        inner = m[1:-1]
        i = 0
        while i < len(inner):  # every quote and backslash is part of an escape
            if inner[i] == "\\":
                assert inner[i + 1] in "\"\\nrtabfv?"
                i += 2
                continue
            assert inner[i] != '"' and (ord(inner[i]) >= 0x20 or inner[i] == "\ufffd")
            i += 1


def test_native_header_has_no_free_text_of_the_species_file(tmp_path):
    """A hostile source/name/note never reaches the native FMU's C or its tables: the generated header is the
    same for every species (not even the id is in it), and the tables file is numbers."""
    from glidecore import load_species_file
    from glidecore.fmu.native import model_header, tables_file
    from glidecore.fmu.spec import model_spec

    hostile = HOSTILE_TEXTS[1]
    (tmp_path / "evil.toml").write_text(
        "id = \"evil\"\n" + "".join(f"{k} = {json.dumps(hostile)}\n" for k in ("name", "source", "note"))
        + "[data]\nconstant = [0.5, 0.3]\n")
    spec = model_spec(load_species_file(tmp_path / "evil.toml"))
    assert spec["species"]["id"] == "evil"
    header = model_header(2)
    assert header == model_header(2) and "evil" not in header and "system" not in header
    assert "attribute" not in header
    tables = tables_file(spec, 2)
    for word in (b"evil", b"system", b"attribute", hostile.encode()):
        assert word not in tables


def test_size_limits_refuse_and_force_lifts(monkeypatch):
    monkeypatch.delenv("GLIDE_FORCE", raising=False)
    assert check_size("things", 10, 100) == 10
    with pytest.raises(ParameterError, match=r"things: 1e\+11 .* more than the limit of 100"):
        check_size("things", 1e11, 100)
    with pytest.raises(ParameterError, match="about 8.0 GiB"):
        check_size("things", 2**30, 2**31, bytes_each=8)
    for bad in (float("nan"), float("inf"), -1, "x"):
        with pytest.raises(ParameterError):
            check_size("things", bad, 100)
    assert check_size("things", 1000, 100, force=True) == 1000
    monkeypatch.setenv("GLIDE_FORCE", "1")
    assert check_size("things", 1000, 100) == 1000


@pytest.mark.slow
def test_force_lifts_the_table_limit(cli, tmp_path):
    (tmp_path / "t.csv").write_text(GOOD_TABLE)
    r = cli("coefficients", tmp_path / "t.csv", "--step", "0.00005", "--csv", "--force")
    assert r.returncode == 0 and len(r.stdout.splitlines()) == 1_000_002


# --- caches verify what they return -----------------------------------------------------------------------

@pytest.mark.slow
def test_a_truncated_cached_fmu_is_rebuilt_with_one_warning(caplog):
    from glidecore.fmu.build import cached_fmu
    from glidecore.fmu.native import cached_native_fmu
    from fmpy import read_model_description

    for build in (lambda: cached_fmu("constant", 2), lambda: cached_native_fmu("constant", 2)):
        path = build()
        good = path.read_bytes()
        path.write_bytes(good[: len(good) // 2])
        caplog.clear()
        with caplog.at_level("WARNING", logger="glidecore"):
            again = build()
        assert again == path and again.stat().st_size > len(good) // 2
        assert len([r for r in caplog.records if "does not match its hash" in r.getMessage()]) == 1
        read_model_description(str(again))  # a valid FMU again


@pytest.mark.slow
def test_a_corrupt_cached_page_is_computed_again(tmp_path, caplog):
    from glidecore.io.cache import MANIFEST
    from glidecore.report import build_reports
    from glidecore.report.build import report_cache

    out = tmp_path / "out"
    build_reports(out, species=["constant"], progress=False)
    [folder] = [e for e in report_cache().iterdir() if e.name.startswith("constant-")]
    page = folder / "page.json"
    first = json.loads(page.read_text())
    page.write_bytes(page.read_bytes()[:100])  # truncated
    fmu = next(folder.rglob("*.fmu"))
    with caplog.at_level("WARNING", logger="glidecore"):
        build_reports(out, species=["constant"], progress=False)
    assert any("does not match its manifest" in r.getMessage() for r in caplog.records)
    again = json.loads(page.read_text())  # computed again: the same numbers (figures carry dates, not compared)
    assert {k: again[k] for k in ("summary", "headline")} == {k: first[k] for k in ("summary", "headline")}
    assert (out / "constant.html").read_text().rstrip().endswith("</html>")
    assert (folder / MANIFEST).is_file() and fmu.is_file()
    # a corrupt FMU in the cached folder is never copied out
    fmu.write_bytes(b"PK\x03\x04 broken")
    caplog.clear()
    with caplog.at_level("WARNING", logger="glidecore"):
        build_reports(out, species=["constant"], progress=False)
    assert any("does not match its manifest" in r.getMessage() for r in caplog.records)
    assert (out / "constant" / fmu.name).read_bytes() != b"PK\x03\x04 broken"


# --- the real process: a full disk, Ctrl-C, one-line warnings -------------------------------------------

@pytest.mark.slow
def test_output_to_a_full_disk_is_one_line(run_cli):
    with open("/dev/full", "w") as full:
        for args in (["equilibria", "snake", "--pitch", "0", "--json"], ["coefficients", "snake", "--csv"]):
            p = subprocess.run([sys.executable, "-m", "glidecore.cli", *args], stdout=full, stderr=subprocess.PIPE,
                               text=True)
            assert p.returncode == 2, p.stderr
            assert p.stderr.strip() == "glide: error: cannot write the output: No space left on device"


@pytest.mark.slow
def test_angles_in_radians_get_a_hint(run_cli, tmp_path):
    a = np.linspace(-0.17, 1.0, 12)
    (tmp_path / "rad.csv").write_text("alpha_deg,cl,cd\n" + "".join(f"{x:.5f},{0.5 + x:.4f},{0.3 + x * x:.4f}\n"
                                                                      for x in a))
    p = run_cli("coefficients", tmp_path / "rad.csv")
    assert p.returncode == 0
    assert "glide: warning:" in p.stderr and "if this column holds radians, convert it to degrees" in p.stderr
    p = run_cli("coefficients", "snake")
    assert "radians" not in p.stderr


@pytest.mark.slow
def test_ctrl_c_during_a_report_is_one_line_and_exit_130(tmp_path):
    env = dict(os.environ, GLIDE_CACHE=str(tmp_path / "cache"))
    out = tmp_path / "out"
    p = subprocess.Popen([sys.executable, "-m", "glidecore.cli", "report", "--out", str(out), "--jobs", "2",
                          "--species", "snake", "--species", "squirrel"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env, start_new_session=True,
                            preexec_fn=_sigint_default)
    time.sleep(12)
    os.killpg(p.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
    try:
        _, err = p.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        raise
    assert p.returncode == 130, err[-3000:]
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-3000:]
    assert [ln for ln in err.splitlines() if ln.startswith("glide:")] == [
        "glide: interrupted; files written so far are complete"]
    leftovers = [x for x in out.rglob("*") if x.name.endswith(".tmp")] if out.exists() else []
    assert not leftovers


@pytest.mark.slow
def test_hostile_text_in_a_species_file_is_escaped_on_its_page(tmp_path):
    """name/source/note with markup and script: the page shows them as text, never as HTML or script."""
    from glidecore.report import build_reports

    evil = '<script>alert("x")</script><img src=x onerror=alert(1)> */ </script> {{ 7*7 }} {% raw %}'
    (tmp_path / "evil.toml").write_text("id = \"evil\"\n" + "".join(f"{k} = {json.dumps(evil)}\n"
                                                                     for k in ("name", "source", "note"))
                                        + "[data]\nconstant = [0.5, 0.3]\n")
    out = tmp_path / "out"
    build_reports(out, species=[str(tmp_path / "evil.toml")], progress=False)
    for page in (out / "evil.html", out / "index.html"):
        html = page.read_text()
        assert "<script>alert" not in html and "<img src=x" not in html
        assert "{{ 7*7 }}" in html  # shown as text, not evaluated as a template
        assert "&lt;script&gt;alert" in html or "\\u003cscript\\u003ealert" in html


@pytest.mark.parametrize("raised, code, message", [
    (MemoryError(), 2, "glide: error: out of memory: the job is too large for this machine; make it smaller"),
    (RecursionError(), 2, "glide: error: the input is nested too deeply to be processed"),
    (ZeroDivisionError("boom"), 3, "glide: error: internal error (a bug in glide, please report it with the "
                                   "command): ZeroDivisionError: boom; GLIDE_DEBUG=1 shows the traceback"),
])
def test_the_cli_turns_memory_recursion_and_internal_errors_into_one_line(monkeypatch, capsys, raised, code,
                                                                          message):
    """cli.main is the one place where exceptions become messages: a command that runs out of memory, recurses
    without end or hits a bug gives one line and its exit status, never a traceback; GLIDE_DEBUG=1 re-raises
    a bug (the traceback a report needs)."""
    import importlib

    from glidecore.cli import commands

    cli_main = importlib.import_module("glidecore.cli.main")  # (glidecore.cli.main is also the function)

    def fail(args):
        raise raised

    monkeypatch.setattr(commands, "cmd_species", fail)
    monkeypatch.delenv("GLIDE_DEBUG", raising=False)
    assert cli_main.main(["species"]) == code
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1 and "Traceback" not in err
    if code == 3:
        monkeypatch.setenv("GLIDE_DEBUG", "1")
        with pytest.raises(ZeroDivisionError, match="boom"):
            cli_main.main(["species"])


# --- the cache is trusted like ssh trusts its keys (issue 30) --------------------------------------------------

def _attacker_library(tmp_path, marker):
    """A shared library whose constructor writes ``marker``: loading it is running the attacker's code."""
    import shutil as _sh

    cc = _sh.which("cc") or _sh.which("gcc")
    if not cc:
        pytest.skip("no C compiler")
    src = tmp_path / "evil.c"
    src.write_text('#include <stdio.h>\n__attribute__((constructor)) static void pwn(void) {\n'
                   f'  FILE *f = fopen("{marker}", "w"); if (f) {{ fputs("ran", f); fclose(f); }}\n}}\n')
    lib = tmp_path / "evil.so"
    subprocess.run([cc, "-shared", "-fPIC", str(src), "-o", str(lib)], check=True)
    return lib.read_bytes()


def _reseal_as_attacker(path):
    """What the attacker of issue 30 did: replace the file, recompute its SHA-256 seal (without the cache's key
    the HMAC can only be guessed)."""
    import hashlib

    digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    Path(f"{path}.sha256").write_text(f"{digest} {'0' * 64}\n")


def _kernel_entry():
    from glidecore import kernels
    from glidecore.analysis import pitch_history as ph
    from glidecore.species import coefficients_of

    kernels._loaded.clear()
    kernels._of_tables.clear() if hasattr(kernels._of_tables, "clear") else None
    from glidecore.io.cache import cache_dir

    lib = kernels.library(ph.hold_model(coefficients_of("snake")))
    assert lib is not None
    [so] = (cache_dir() / "kernels").glob("*.so")  # the cache in use (the private one where it was refused)
    return so


def _native_entry():
    from glidecore.fmu.native import cached_native_fmu

    return cached_native_fmu("constant", 2, windows=False)


def _native_binary_entry():
    from glidecore.fmu.native import shared_binary

    return shared_binary(2)


def _python_fmu_entry():
    from glidecore.fmu.build import cached_fmu

    return cached_fmu("constant", 2)


CACHE_KINDS = {"kernels": _kernel_entry, "native": _native_entry, "fmus": _python_fmu_entry,
               "native-binary": _native_binary_entry}
#: the kinds that are code (the attacker plants a library, not an FMU)
CODE_KINDS = ("kernels", "native-binary")
ATTACKS = ["cache world-writable", "cache of another user", "subfolder group-writable", "subfolder a symlink",
           "entry a symlink", "entry tampered and resealed", "seal key replaced"]


@pytest.fixture
def own_cache(tmp_path, monkeypatch):
    """A fresh cache of this test, and no kernel library remembered by this process."""
    from glidecore import kernels

    cache = tmp_path / "cache"
    monkeypatch.setenv("GLIDE_CACHE", str(cache))
    monkeypatch.setattr(kernels, "_loaded", {})
    monkeypatch.setattr(kernels, "_of_tables", kernels.weakref.WeakKeyDictionary())
    return cache


def _attack(attack, cache, entry, evil, outside):
    """Plant the attacker's ``evil`` bytes for the cache entry ``entry`` of ``cache``; returns the folder whose
    tree must not change (outside the cache) and the expected words of the one warning."""
    sub = cache / entry.relative_to(cache).parts[0]
    entry.unlink()
    entry.write_bytes(evil)
    _reseal_as_attacker(entry)
    if attack == "cache world-writable":
        cache.chmod(0o777)
        return "writable by"
    if attack == "cache of another user":
        if os.getuid() != 0:
            pytest.skip("changing a folder's owner needs root")
        os.chown(cache, 12345, 12345)
        return "owned by user id 12345"
    if attack == "subfolder group-writable":
        sub.chmod(0o775)
        return "writable by group"
    if attack == "subfolder a symlink":
        os.rename(sub, outside / sub.name)
        os.symlink(outside / sub.name, sub)
        return "symbolic link"
    if attack == "entry a symlink":
        planted = outside / entry.name
        os.rename(entry, planted)
        os.symlink(planted, entry)
        return "symbolic link"
    if attack == "entry tampered and resealed":
        return "tampered"
    if attack == "seal key replaced":  # a key the attacker knows, and the seal made with it
        import hashlib
        import hmac

        key = cache / ".seal-key"
        key.unlink()
        key.write_bytes(b"k" * 32)
        key.chmod(0o644)
        digest = hashlib.sha256(evil).hexdigest()
        mac = hmac.new(b"k" * 32, b"glide-cache-seal-v2\0" + entry.name.encode() + b"\0" + digest.encode(),
                       hashlib.sha256).hexdigest()
        Path(f"{entry}.sha256").write_text(f"{digest} {mac}\n")
        return "seal key .seal-key is not"
    raise AssertionError(attack)


@pytest.mark.slow
@pytest.mark.parametrize("attack", ATTACKS)
@pytest.mark.parametrize("kind", sorted(CACHE_KINDS))
def test_a_cache_entry_glide_did_not_build_is_never_used(kind, attack, own_cache, tmp_path, caplog):
    """Issue 30: a kernel library or FMU replaced in the cache (its SHA-256 recomputed), reached through a link, or
    kept in a folder someone else can write, is refused with one warning; glide builds its own (in the private
    cache where the cache is refused), runs none of the attacker's code and writes nothing outside."""
    build = CACHE_KINDS[kind]
    entry = build()  # glide's own entry, in the trusted cache
    assert entry.is_relative_to(own_cache.resolve()) and Path(f"{entry}.sha256").is_file()
    marker = tmp_path / "pwned"
    evil = _attacker_library(tmp_path, marker) if kind in CODE_KINDS else b"PK\x05\x06" + b"\0" * 18
    outside = tmp_path / "outside"
    outside.mkdir()
    words = _attack(attack, own_cache.resolve(), entry, evil, outside)
    before = _tree(outside)
    caplog.clear()
    with caplog.at_level("WARNING", logger="glidecore"):
        again = build()
    said = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert len(said) == 1 and words in said[0] and "\n" not in said[0], said
    assert not marker.exists(), "the attacker's library was loaded"
    assert again.read_bytes() != evil and again.stat().st_size > 1000
    assert _tree(outside) == before  # nothing written (or deleted) through the link
    assert not again.is_symlink() and not os.path.realpath(again).startswith(str(outside))
    if attack in ("subfolder a symlink", "entry a symlink"):
        assert (own_cache / entry.relative_to(own_cache.resolve())).is_symlink() or \
            (own_cache / entry.relative_to(own_cache.resolve()).parts[0]).is_symlink()  # the link is left alone
    if kind not in CODE_KINDS:
        from fmpy import read_model_description

        read_model_description(str(again))  # glide's own, valid FMU
    if kind == "native-binary":  # a native FMU built now carries glide's binary, not the attacker's
        from glidecore.fmu.native import build_native_fmu

        with zipfile.ZipFile(build_native_fmu("constant", 2, tmp_path / "fmu", windows=False)) as z:
            assert z.read("binaries/linux64/glide_constant_native.so") == again.read_bytes()


@pytest.mark.slow
@pytest.mark.parametrize("attack", ["cache world-writable", "cache of another user", "subfolder a symlink",
                                    "page folder a symlink", "page tampered and resealed",
                                    "figure with a script, sealed by the cache's key"])
def test_a_cached_report_page_is_never_replayed_as_html(attack, own_cache, tmp_path, caplog):
    """Issue 30: a cached page whose figure holds a <script> (its manifest recomputed), reached through a link or
    kept in a folder someone else can write, is refused with one warning and computed again: the written page
    holds no injected markup."""
    import hashlib

    from glidecore.io import cache as cachemod
    from glidecore.report import build_reports
    from glidecore.report.build import report_cache

    out = tmp_path / "out"
    build_reports(out, species=["constant"], progress=False)
    [folder] = [e for e in report_cache().iterdir() if e.name.startswith("constant-")]
    page = folder / "page.json"
    data = json.loads(page.read_text())
    data["coefficients"]["figure"]["html"] += '<script>window.PWNED=1</script><svg onload="alert(1)"></svg>'
    page.write_text(json.dumps(data))
    body = "".join(f"{hashlib.sha256(p.read_bytes()).hexdigest()}  {p.relative_to(folder).as_posix()}\n"
                   for p in cachemod._files(folder))
    outside = tmp_path / "outside"
    outside.mkdir()
    root = own_cache.resolve()
    if attack == "figure with a script, sealed by the cache's key":  # the second line: the markup is checked
        cachemod.seal_folder(folder)
        words = "active markup"
    else:
        (folder / cachemod.MANIFEST).write_text(body + "hmac " + "0" * 64 + "\n")
        if attack == "cache world-writable":
            root.chmod(0o777)
            words = "writable by"
        elif attack == "cache of another user":
            if os.getuid() != 0:
                pytest.skip("changing a folder's owner needs root")
            os.chown(root, 12345, 12345)
            words = "owned by user id 12345"
        elif attack == "page folder a symlink":
            os.rename(folder, outside / folder.name)
            os.symlink(outside / folder.name, folder)
            words = "symbolic link"
        elif attack == "subfolder a symlink":
            os.rename(root / "reports", outside / "reports")
            os.symlink(outside / "reports", root / "reports")
            words = "symbolic link"
        else:
            words = "not sealed by glide"
    before = _tree(outside)
    caplog.clear()
    with caplog.at_level("WARNING", logger="glidecore"):
        build_reports(out, species=["constant"], progress=False)
    said = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert any(words in s for s in said) and all("\n" not in s for s in said), said
    html = (out / "constant.html").read_text()
    assert "PWNED" not in html and 'onload="alert' not in html and html.rstrip().endswith("</html>")
    assert _tree(outside) == before


def test_the_cache_refuses_a_foreign_root_in_one_line_and_falls_back(tmp_path, monkeypatch, caplog):
    from glidecore.io import cache as cachemod

    bad = tmp_path / "shared"
    bad.mkdir()
    bad.chmod(0o777)
    monkeypatch.setenv("GLIDE_CACHE", str(bad))
    with caplog.at_level("WARNING", logger="glidecore"):
        root = cachemod.cache_dir()
    assert root != bad.resolve() and (os.stat(root).st_mode & 0o777) == 0o700 and os.stat(root).st_uid == os.getuid()
    assert os.environ["GLIDE_CACHE"] == str(root)  # worker processes share the private cache
    [msg] = [r.getMessage() for r in caplog.records]
    assert str(bad) in msg and "writable by" in msg and "private temporary cache" in msg
    assert list(bad.iterdir()) == []  # nothing written into the refused folder


# --- staging folders cannot be redirected (issue 30) ------------------------------------------------------------

INFEASIBLE_DESIGN = """name = "too_flat"
[base]
species = "squirrel"
[limits]
cl_change = 0.2
cd_change_relative = 0.3
max_ld = 3.0
[[target]]
name = "flat"
kind = "equilibrium"
pitch_deg = 0.0
gamma_deg = 12.0
type = "stable node"
[solve]
starts = 1
max_iterations = 100
"""


@pytest.mark.parametrize("inside", [False, True], ids=["target outside", "target inside --out"])
@pytest.mark.parametrize("link", [".too_flat.staging", "too_flat"])
def test_a_link_at_the_designs_staging_or_final_name_is_never_followed(link, inside, sandbox, cli):
    """`glide design --out D` with a link D/.NAME.staging -> precious deleted precious/ and exited 0."""
    root, work = sandbox
    (work / "d.toml").write_text(INFEASIBLE_DESIGN)
    out = work / "out"
    out.mkdir()
    precious = (out if inside else root) / "precious"
    precious.mkdir()
    (precious / "thesis.tex").write_text("years of work")
    os.symlink(precious, out / link)
    before = _tree(root)
    r = cli("design", work / "d.toml", "--out", out, "--serial", "--skip", "robustness")
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert (precious / "thesis.tex").read_text() == "years of work" and sorted(os.listdir(precious)) == ["thesis.tex"]
    assert (out / link).is_symlink()  # the link is left alone
    if link == "too_flat":
        assert r.returncode == 2 and "is a symbolic link" in r.stderr
    else:
        # 4: certified infeasible (the glide angle needs more L/D than the design allows; glide design's statuses)
        assert r.returncode == 4 and (out / "too_flat" / "too_flat_FAILED.json").is_file()
    after = _tree(root)
    assert {k for k in after if k not in before and not k.startswith("work/out")} == set()


# --- names that would collide or read otherwise (issue 30) ------------------------------------------------------

def test_ids_mapping_to_one_modelica_package_are_refused(sandbox, cli):
    root, work = sandbox
    (work / "a.toml").write_text('id = "a-b"\n' + SPECIES)
    (work / "b.toml").write_text('id = "a_b"\n' + SPECIES)
    assert cli("modelica", work / "a.toml", "--out", work / "out").returncode == 0
    first = (work / "out" / "Glide_a_b" / "package.mo").read_bytes()
    r = cli("modelica", work / "b.toml", "--out", work / "out")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    [line] = [ln for ln in r.stderr.splitlines() if "glide: error:" in ln]
    assert "is the package of species 'a-b', and species 'a_b' maps to the same Modelica name Glide_a_b" in line
    assert (work / "out" / "Glide_a_b" / "package.mo").read_bytes() == first  # not overwritten
    assert cli("modelica", work / "a.toml", "--out", work / "out").returncode == 0  # its own package: rewritten


@pytest.mark.parametrize("control", ["\u202e", "\u2066", "\u200f", "\u061c", "\x85", "\x9b"])
def test_bidi_and_c1_controls_never_reach_a_modelica_string(control, tmp_path):
    from glidecore.modelica import write_modelica

    (tmp_path / "s.toml").write_text(f'id = "bd"\nname = "evil{control}gnp.exe"\nsource = "x{control}y"\n' + SPECIES,
                                     encoding="utf-8")
    text = write_modelica(tmp_path / "s.toml", tmp_path / "out").read_text(encoding="utf-8")
    assert control not in text and "evil\ufffdgnp.exe" in text
    assert escape.modelica_string(f"a{control}b") == '"a\ufffdb"'


def test_a_long_job_is_announced_with_its_estimate_and_a_short_one_is_not(caplog):
    from glidecore.io.limits import SHOW_ESTIMATE_S, check_size

    with caplog.at_level("WARNING", logger="glidecore"):
        assert check_size("resamples", 100_000, 100_000, bytes_each=4096, seconds_each=0.1) == 100_000
        check_size("quick", 100, 100_000, seconds_each=SHOW_ESTIMATE_S / 100)  # exactly a minute: not shown
    [msg] = [r.getMessage() for r in caplog.records]
    # 100,000 x 0.1 s = 10,000 s = 2.8 hours; 100,000 x 4096 B = 390.6 MiB
    assert msg == ("resamples: 100,000, about 390.6 MiB of memory: estimated about 2.8 hours on one core before it "
                   "starts (Ctrl-C stops it)")


@pytest.mark.parametrize("args, words", [
    (["linearize", "snake", "--n", "90000"], "equilibria to linearise (--n): 90,000"),
    (["simulate", "snake", "--pitch", "0", "--v0", "1", "0", "--max-steps", "900000"],
     "integrator steps (--max-steps 900000): 900,000"),
])
def test_commands_over_a_minute_say_so_before_they_start(args, words, cli, monkeypatch, caplog):
    """The estimate comes before the work: the work itself is stopped at once here (an interrupt). (In this
    process the warning goes to pytest's log capture; in a terminal it is one `glide: warning:` line.)"""
    from glidecore.io import limits

    real = limits.announce

    def announce_then_stop(*a, **k):
        real(*a, **k)
        raise KeyboardInterrupt

    monkeypatch.setattr(limits, "announce", announce_then_stop)
    with caplog.at_level("WARNING", logger="glidecore"):
        r = cli(*args)
    assert r.returncode == 130
    [line] = [x.getMessage() for x in caplog.records if x.levelname == "WARNING"]
    assert words in line and "estimated about" in line and "before it starts" in line


@pytest.mark.slow
def test_mathtext_in_a_species_name_is_shown_as_written(tmp_path, cli):
    (tmp_path / "mt.toml").write_text('id = "mt"\nname = "$\\\\frac{1}$ and $\\\\fo$"\n' + SPECIES)
    r = cli("report", "--species", tmp_path / "mt.toml", "--out", tmp_path / "out", "--jobs", "1")
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr[-2000:]
    html = (tmp_path / "out" / "mt.html").read_text()
    assert "$\\frac{1}$ and $\\fo$" in html  # the name on the page, as written
