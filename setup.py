"""ament_python package pbd_grasp: nodes under lib/pbd_grasp, data under share/pbd_grasp."""
import os
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "pbd_grasp"
NODES = (
    "glove",
    "grasp_classifier",
    "object_recognizer",
    "grasp_mapper",
    "hybrid_controller",
    "hand_sim",
    "recorder",
    "player",
    "foxglove_bridge",
    "cell_container",
)


def share_tree(folder):
    """data_files entries installing every file below `folder` to share/pbd_grasp/<folder>."""
    entries = {}
    for path in glob(os.path.join(folder, "**", "*"), recursive=True):
        if os.path.isfile(path):
            target = os.path.join("share", PACKAGE, os.path.dirname(path))
            entries.setdefault(target, []).append(path)
    return sorted(entries.items())


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ]
    + share_tree("models")
    + share_tree("config")
    + share_tree("bags")
    + [("share/" + PACKAGE + "/docs", ["docs/contracts.md"])],  # the nodes' contracts (--external reads them)
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="pbd_grasp developers",
    maintainer_email="pbd-grasp@example.org",
    description="Programming-by-Demonstration grasping cell in simulation (ROS 2 Jazzy)",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [f"{node} = {PACKAGE}.nodes.{node}:main" for node in NODES]
        + ["pbd-grasp = pbd_grasp.cli:main"],
        # Plug-ins found by name (pbd_grasp.control.registry); a user's package declares its own.
        "pbd_grasp.control_laws": [
            "hybrid = pbd_grasp.control.hybrid:HybridController",
            "position = pbd_grasp.control.position:PositionLaw",
        ],
        "pbd_grasp.grasp_classifiers": [
            "logistic = pbd_grasp.grasp_recognition.classifier:GraspClassifier",
            "knn = pbd_grasp.grasp_recognition.knn:NearestNeighbours",
        ],
    },
)
