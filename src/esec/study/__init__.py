"""The chapter-5 human prediction study: scenes, the browser app, results files, analysis.

Thesis ch. 5: participants watch cube scenes, press a key the moment they know the action,
then name it; their predictability is compared with ESEC's (Table 5.1, Figs. 5.7-5.15).
"""

from esec.study.results import (
    Trial,
    format_line,
    parse_line,
    read_results,
    read_results_dir,
    write_results_dir,
)
from esec.study.scenes import THESIS_ACTIONS, Scene, SceneCatalogue, action_key, display_name
from esec.study.store import Progress, StudyStore, order_for

__all__ = [
    "THESIS_ACTIONS",
    "Progress",
    "Scene",
    "SceneCatalogue",
    "StudyStore",
    "Trial",
    "action_key",
    "display_name",
    "format_line",
    "order_for",
    "parse_line",
    "read_results",
    "read_results_dir",
    "write_results_dir",
]
