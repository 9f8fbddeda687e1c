"""Search (Algorithm 2), whole-character fitting, controller files, reconstruction and transfer."""

from __future__ import annotations

from typing import TYPE_CHECKING

from snnctl._lazy import lazy_exports

# eager: these functions have the names of their modules, which importing the module would bind here instead
from snnctl.search.evaluate import evaluate, evaluate_genomes, simulate_controller
from snnctl.search.reconstruct import lag_seconds, reconstruct, velocity_lag_seconds

__all__ = ["DofTask", "FamilyTask", "make_task", "make_family_task", "task_from_track", "with_drive",
           "shared_ease", "directional_ease", "coarticulated_ease", "EASE_POLICIES",
           "fit_dof", "FitResult", "SearchSettings", "Execution",
           "mutate",
           "START", "NEIGHBOURHOODS", "SEARCHES", "SEARCH_PRESETS", "tune_genes", "evaluate", "evaluate_genomes",
           "simulate_controller",
           "ControllerEntry", "ControllerSet", "save_controllers", "load_controllers", "fit_character",
           "connect", "character_dofs", "reconstruct", "lag_seconds", "velocity_lag_seconds", "write_report",
           "format_table", "summary_line"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "snnctl.search.astar": ("NEIGHBOURHOODS", "SEARCH_PRESETS", "SEARCHES", "START", "FitResult", "fit_dof", "mutate",
                            "tune_genes"),
    "snnctl.search.character": ("character_dofs", "connect", "fit_character"),
    "snnctl.search.controllers": ("ControllerEntry", "ControllerSet", "load_controllers", "save_controllers"),
    "snnctl.search.report": ("format_table", "summary_line", "write_report"),
    "snnctl.search.settings": ("Execution", "SearchSettings"),
    "snnctl.search.task": ("EASE_POLICIES", "DofTask", "FamilyTask", "coarticulated_ease", "directional_ease",
                           "make_family_task",
                           "make_task", "shared_ease", "task_from_track", "with_drive"),
})

if TYPE_CHECKING:
    from snnctl.search.astar import (
        NEIGHBOURHOODS,
        SEARCH_PRESETS,
        SEARCHES,
        START,
        FitResult,
        fit_dof,
        mutate,
        tune_genes,
    )
    from snnctl.search.character import character_dofs, connect, fit_character
    from snnctl.search.controllers import ControllerEntry, ControllerSet, load_controllers, save_controllers
    from snnctl.search.report import format_table, summary_line, write_report
    from snnctl.search.settings import Execution, SearchSettings
    from snnctl.search.task import (
        EASE_POLICIES,
        DofTask,
        FamilyTask,
        coarticulated_ease,
        directional_ease,
        make_family_task,
        make_task,
        shared_ease,
        task_from_track,
        with_drive,
    )
