"""Files are never written through a link planted in a folder the user named (bag folders travel as
tarballs and git trees, which keep symlinks), and a bag is read only from inside its folder."""
import os
import sys

import pytest
import yaml
from bag_samples import write_sample

from pbd_grasp.bag import BagReader, MetadataError, RecoverError, recover
from pbd_grasp.bag.metadata import METADATA_FILE
from pbd_grasp.graph.processes import Launcher
from pbd_grasp.infra import safefile

SECRET = b"the user's own file\n"


@pytest.fixture
def victim(tmp_path):
    """A file outside the named folder that a planted link points to; the test checks it is untouched."""
    path = tmp_path / "victim"
    path.write_bytes(SECRET)
    return path


def test_create_refuses_a_planted_link_and_leaves_its_target_alone(tmp_path, victim):
    out = tmp_path / "out"
    out.mkdir()
    (out / "x.log").symlink_to(victim)
    with pytest.raises(safefile.UnsafePathError, match="x.log: a link"):
        safefile.create(out / "x.log", append=True)
    with pytest.raises(FileExistsError):
        safefile.create(out / "x.log")
    assert victim.read_bytes() == SECRET


@pytest.mark.parametrize("kind", ["symlink", "hardlink"])
def test_create_replace_removes_the_link_and_writes_a_new_file(tmp_path, victim, kind):
    out = tmp_path / "out"
    out.mkdir()
    (out / "x.log").symlink_to(victim) if kind == "symlink" else os.link(victim, out / "x.log")
    with safefile.create(out / "x.log", replace=True) as f:
        f.write(b"new")
    assert victim.read_bytes() == SECRET
    assert (out / "x.log").read_bytes() == b"new" and not (out / "x.log").is_symlink()


def test_a_folder_below_the_named_one_is_never_a_link(tmp_path, victim):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    (out / "logs").symlink_to(elsewhere)
    with pytest.raises(safefile.UnsafePathError, match="logs: a link or not a folder"):
        safefile.create(out / "logs" / "player.log", root=out)
    with pytest.raises(safefile.UnsafePathError):
        safefile.folder(out / "logs" / "deeper", root=out)
    with pytest.raises(safefile.UnsafePathError):
        Launcher(out / "logs", root=out)
    assert list(elsewhere.iterdir()) == []


def test_atomic_writes_replace_a_link_never_follow_it_and_leave_no_temp_file(tmp_path, victim):
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.md").symlink_to(victim)
    safefile.write(out / "report.md", "# report\n")
    assert victim.read_bytes() == SECRET
    assert (out / "report.md").read_text() == "# report\n" and not (out / "report.md").is_symlink()
    with pytest.raises(ZeroDivisionError), safefile.atomic(out / "half.bin") as f:
        f.write(b"half")
        1 / 0
    assert sorted(p.name for p in out.iterdir()) == ["report.md"], "a failed write leaves nothing behind"


@pytest.mark.parametrize("name", ["../x", "a/../../x", "/etc/passwd"])
def test_paths_out_of_the_named_folder_are_refused(tmp_path, name):
    out = tmp_path / "out"
    with pytest.raises(safefile.UnsafePathError):
        safefile.create(out / name if not name.startswith("/") else name, root=out)
    with pytest.raises(safefile.UnsafePathError):
        safefile.inside(out, name)


def test_launcher_logs_never_overwrite_a_planted_link(tmp_path, victim):
    out = tmp_path / "replay"
    (out / "logs").mkdir(parents=True)
    (out / "logs" / "player.log").symlink_to(victim)
    with Launcher(out / "logs", root=out) as launcher:
        process = launcher.run("player", [sys.executable, "-c", "print('hello')"])
        process.popen.wait(timeout=30)
    assert victim.read_bytes() == SECRET
    assert "hello" in (out / "logs" / "player.log").read_text()


def test_recover_never_writes_through_a_planted_metadata_temp_link(tmp_path, victim):
    bag = tmp_path / "b"
    write_sample(bag, n_joint=200)
    (bag / METADATA_FILE).unlink()
    (bag / "metadata.yaml.tmp").symlink_to(victim)
    (bag / "metadata.yaml").symlink_to(tmp_path / "victim")  # the file itself a link too
    recover(bag)
    assert victim.read_bytes() == SECRET
    assert not (bag / METADATA_FILE).is_symlink() and BagReader(bag).validate()["/hand/joint_states"] == 200


@pytest.mark.parametrize("listed", ["../outside.mcap", "/tmp/outside.mcap", "link.mcap"])
def test_a_bag_is_read_only_from_inside_its_folder(tmp_path, listed):
    other = tmp_path / "other"
    write_sample(other, n_joint=50)
    outside = next(other.glob("*.mcap"))
    (tmp_path / "outside.mcap").write_bytes(outside.read_bytes())
    bag = tmp_path / "b"
    write_sample(bag, n_joint=50)
    if listed == "link.mcap":
        (bag / "link.mcap").symlink_to(tmp_path / "outside.mcap")
    meta = yaml.safe_load((bag / METADATA_FILE).read_text())
    info = meta["rosbag2_bagfile_information"]
    info["relative_file_paths"] = [listed]
    info["files"][0]["path"] = listed
    (bag / METADATA_FILE).write_text(yaml.safe_dump(meta))
    with pytest.raises(MetadataError, match="read only from inside its folder"):
        BagReader(bag)
    if listed == "link.mcap":
        with pytest.raises(RecoverError, match="outside the folder"):
            recover(bag)
