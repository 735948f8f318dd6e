"""The workspace the bootstrap builds: package manifests, ament index, colcon install layout."""
from pathlib import Path

from catkin_pkg.package import parse_package

from pbd_grasp.infra.resources import share_dir

ROOT = Path(__file__).resolve().parents[2]
NODES = ("glove", "grasp_classifier", "object_recognizer", "grasp_mapper", "hybrid_controller",
         "hand_sim", "recorder", "player")


def test_both_package_manifests_parse_with_catkin_pkg():
    app = parse_package(ROOT / "package.xml")
    msgs = parse_package(ROOT / "msg_defs" / "package.xml")
    assert app.name == "pbd_grasp" and app.get_build_type() == "ament_python"
    assert msgs.name == "pbd_grasp_msgs" and msgs.get_build_type() == "ament_cmake"
    assert "pbd_grasp_msgs" in {d.name for d in app.exec_depends}
    assert "rosidl_interface_packages" in {g.name for g in msgs.member_of_groups}


def test_ament_index_lists_both_packages():
    from ament_index_python.packages import get_package_share_directory, get_packages_with_prefixes

    packages = get_packages_with_prefixes()
    assert "pbd_grasp" in packages and "pbd_grasp_msgs" in packages
    msg_share = Path(get_package_share_directory("pbd_grasp_msgs"))
    assert (msg_share / "msg" / "GraspPlan.msg").is_file()


def test_colcon_install_has_every_node_executable_under_lib_pbd_grasp():
    lib = ROOT / "install" / "pbd_grasp" / "lib" / "pbd_grasp"
    for node in NODES:
        executable = lib / node
        assert executable.is_file(), executable
        assert executable.stat().st_mode & 0o111, f"{executable} is not executable"


def test_data_is_found_through_the_package_not_the_cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert (share_dir() / "config").is_dir()
    installed = ROOT / "install" / "pbd_grasp" / "share" / "pbd_grasp"
    assert (installed / "package.xml").exists()
