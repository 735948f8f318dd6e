"""Every verb checks its arguments when it parses them: a wrong one is a one-line argparse error with
exit code 2 before anything starts (no node process, no traceback)."""
import os
import stat
import subprocess
from pathlib import Path

import pytest

from pbd_grasp.cli import main
from pbd_grasp.infra.procfs import children

NOT_SQLITE = Path(__file__)  # this file: not a database


@pytest.fixture(scope="module")
def read_only(tmp_path_factory):
    """A folder on a read-only file system (a tmpfs mounted ro, as root), else a folder without write
    permission (which root can still write: then the tests that need it are skipped)."""
    folder = tmp_path_factory.mktemp("read_only")
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(folder)],
                             capture_output=True).returncode == 0
    if not mounted:
        folder.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        (folder / ".probe").touch()
        writable = True
    except OSError:
        writable = False
    yield None if writable else folder
    if mounted:
        subprocess.run(["umount", str(folder)], check=False)
    else:
        folder.chmod(stat.S_IRWXU)


BAD = [
    ("demo --seed -5", "--seed: must be within [0, 4294967295], got -5"),
    ("demo --demonstrator -1", "--demonstrator: must be within"),
    ("demo --object banana", "--object: invalid choice: 'banana'"),
    ("demo --grasp fist", "--grasp: invalid choice: 'fist'"),
    ("demo --out /proc/nope", "--out: cannot write in /proc/nope"),
    ("demo --out {file}", "exists and is not a folder"),
    ("grasp --retractions -3", "--retractions: must be within [0, 255], got -3"),
    ("grasp --timeout 0", "--timeout: must be within (0, 3600], got 0"),
    ("grasp --domain-id -1", "--domain-id: must be within [0, 232], got -1"),
    ("grasp --domain-id 300", "--domain-id: must be within [0, 232], got 300"),
    ("grasp --plot /proc/fig.png", "--plot: cannot write in /proc"),
    ("grasp --snapshot {ro}/snap.png", "--snapshot: cannot write in"),
    ("grasp --duration -1", "--duration: must be within (0, 600], got -1"),
    ("grasp --duration nan", "--duration: must be finite, got 'nan'"),
    ("grasp --duration 1e9", "--duration: must be within (0, 600], got 1e+09"),
    ("grasp --force -5", "--force: must be within [0, 20], got -5"),
    ("grasp --gains 1 nan 1 1", "--gains: must be finite, got 'nan'"),
    ("grasp --approach 0 0 inf", "--approach: must be finite, got 'inf'"),
    ("grasp --standoff -0.1", "--standoff: must be within (0, 5], got -0.1"),
    ("grasp --pose 5 0 0", "off the table"),
    ("grasp --pose 0 0 1e300", "--pose: must be within"),
    ("grasp --preshape 0 0 0 3", "preshape_rad[3] must be within [0, 2.44346]"),
    ("learn --object rice_box --grasp wrap --grid 0 0 0", "--grid: must be within [1, 1000], got 0"),
    ("learn --object rice_box --grasp wrap --early-stop fastest", "--early-stop: invalid choice: 'fastest'"),
    ("learn --object rice_box --grasp wrap --workers -1", "--workers: must be within [0, 256], got -1"),
    ("learn --object rice_box --grasp wrap --mapping /no/such.yaml", "--mapping: /no/such.yaml is not a readable file"),
    ("learn --object rice_box --grasp wrap --db {not_sqlite}", "is not an SQLite database"),
    ("learn --object rice_box --grasp wrap --db {tmp}", "is not a file"),
    ("learn --object rice_box --grasp wrap --db {ro}/exp.sqlite", "cannot write in"),
    ("learn --object rice_box --grasp wrap --count 0", "--count: must be within"),
    ("learn --object rice_box --grasp wrap --seed -1", "--seed: must be within"),
    ("learn --object rice_box --grasp wrap --scheduler local:0", "--scheduler: local:N, N worker processes: must be"),
    ("learn --object rice_box --grasp wrap --scheduler host:8786", "--scheduler: not tcp://HOST:PORT, tls://HOST:PORT"),
    ("learn --object rice_box --grasp wrap --scheduler tcp://h:99999", "Port out of range"),
    ("learn --object rice_box --grasp wrap --workers 3 --scheduler local:2", "not allowed with argument --workers"),
    ("evaluate position --db {not_sqlite}", "is not an SQLite database"),
    ("evaluate position --trials 0", "--trials: must be within [1, 10000], got 0"),
    ("evaluate rotation --scheduler tcp://host", "--scheduler: not tcp://HOST:PORT, tls://HOST:PORT"),
    ("evaluate position --out /proc/results", "--out: cannot write in /proc/results"),
    ("evaluate bottle-grid --spacing-mm 0", "--spacing-mm: must be within (0, 200], got 0"),
    ("replay /no/such/bag", "bag: /no/such/bag is not a folder"),
    ("replay bags/tripod --rate 0", "--rate: must be within (0, 1000], got 0"),
    ("play bags/tripod --rate -1", "--rate: must be within (0, 1000], got -1"),
    ("record --chunk-size 0", "--chunk-size: must be within [1024, 1073741824], got 0"),
    ("make-bags --grasps fist", "--grasps: invalid choice: 'fist'"),
    ("bench loop --seconds 0", "--seconds: must be within (0, 3600], got 0"),
    ("bench loop --spin-s 1", "--spin-s: must be within [0, 0.01], got 1"),
    ("bench sweep --workers -2", "--workers: must be within [0, 256], got -2"),
    ("bench sweep --scheduler local:x", "--scheduler: local:N, N worker processes: not a whole number"),
    ("train-grasps --trials 0", "--trials: must be within [1, 1000], got 0"),
    ("grasp --bag {tmp}", "exists: choose a new folder"),
    ("demo --bridge --out /proc/nope", "--out: cannot write in /proc/nope"),
    ("bench loop --bridge --bridge-rate 0", "--bridge-rate: must be within (0, 1000], got 0"),
    ("view /no/such/bag --png x.png", "bag: /no/such/bag is not a folder"),
    ("view bags/tripod --png {tmp}", "is a folder, not a file"),
    ("view bags/tripod --png x.png --width 0", "--width: must be within [64, 8192], got 0"),
    ("view bags/tripod --png x.png --time -1", "--time: must be within [0, 86400], got -1"),
    ("best-grasps --bag {tmp}", "exists: choose a new folder"),
    ("best-grasps --bag {tmp}/new --top 0", "--top: must be within [1, 1000], got 0"),
    ("best-grasps --bag {tmp}/new --db {not_sqlite}", "is not an SQLite database"),
    ("bench soak --minutes 0", "--minutes: must be within (0, 1440], got 0"),
]


@pytest.mark.parametrize("argv, message", BAD, ids=[a for a, _ in BAD])
def test_a_bad_argument_is_a_one_line_error_before_anything_starts(argv, message, capsys, tmp_path, read_only,
                                                                  monkeypatch):
    monkeypatch.chdir(Path(__file__).resolve().parents[2])
    if "{ro}" in argv and read_only is None:
        pytest.skip("no read-only folder here (not root: cannot mount; root: ignores permissions)")
    (tmp_path / "file").write_text("x")
    words = [w.format(file=tmp_path / "file", ro=read_only, not_sqlite=NOT_SQLITE, tmp=tmp_path) for w in argv.split()]
    before = set(children(os.getpid()))
    with pytest.raises(SystemExit) as done:
        main(words)
    err = capsys.readouterr().err
    assert done.value.code == 2
    assert message in err and "Traceback" not in err, err
    assert err.strip().splitlines()[-1].startswith(f"pbd-grasp {words[0]}")
    assert set(children(os.getpid())) == before
