"""Find the package's data (models/, config/, bags/) through the package, never the working directory.

Order: $PBD_GRASP_SHARE, the source checkout this module was imported from (editable installs),
then the ament share directory of an installed package (colcon install on a full ROS system).
"""
from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path

PACKAGE = "pbd_grasp"


@lru_cache(maxsize=1)
def share_dir() -> Path:
    """The folder that holds models/, config/ and bags/."""
    override = os.environ.get("PBD_GRASP_SHARE")
    if override:
        return Path(override)
    checkout = Path(__file__).resolve().parents[2]
    if (checkout / "config").is_dir() and (checkout / "package.xml").is_file():
        return checkout
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory(PACKAGE))
    except (ImportError, LookupError) as exc:  # PackageNotFoundError is a LookupError
        raise FileNotFoundError(
            f"cannot find the data of {PACKAGE}: no source checkout at {checkout} and no installed "
            f"share/{PACKAGE} on AMENT_PREFIX_PATH; set PBD_GRASP_SHARE"
        ) from exc


def share_path(*parts: str) -> Path:
    """Path below the share folder, e.g. share_path('models', 'scene.xml')."""
    return share_dir().joinpath(*parts)


def config_path(name: str) -> Path:
    """config/<name>.yaml (name given without the suffix) or config/<name> if it has one."""
    file = name if Path(name).suffix else f"{name}.yaml"
    return share_path("config", file)
