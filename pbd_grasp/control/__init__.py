"""Grasp control: the control-law interface (law), the laws by name (registry: entry points of group
`pbd_grasp.control_laws`), the runner that steps any law safely (runner), and the laws of the tree:
`hybrid` (paper section 3: hybrid, params) and `position` (position). Plain Python; may import
pbd_grasp.parameters (the schema language), robot/ and the vocabulary.

Outside this package only the interface is used: law names, `registry.make`, `LawRunner`, `Setpoints`.
"""
from pbd_grasp.control.law import ControlLaw, Setpoints
from pbd_grasp.control.registry import DEFAULT_LAW, LawNotFound
from pbd_grasp.control.runner import LawRunner, Watchdog

__all__ = ["DEFAULT_LAW", "ControlLaw", "LawNotFound", "LawRunner", "Setpoints", "Watchdog"]
