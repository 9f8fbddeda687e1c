"""Search (Algorithm 2), whole-character fitting, controller files, reconstruction and transfer."""

from snnctl.search.astar import NEIGHBOURHOODS, START, FitResult, fit_dof, mutate
from snnctl.search.character import character_dofs, connect, fit_character
from snnctl.search.controllers import (ControllerEntry, ControllerSet, load_controllers, save_controllers)
from snnctl.search.evaluate import evaluate_genomes, genome_graph, simulate_controller, track_error
from snnctl.search.reconstruct import lag_seconds, reconstruct
from snnctl.search.report import format_table, summary_line, write_report
from snnctl.search.task import DofTask, make_task, task_from_track

__all__ = ["DofTask", "make_task", "task_from_track", "fit_dof", "FitResult", "mutate", "START",
           "NEIGHBOURHOODS", "evaluate_genomes", "genome_graph", "simulate_controller", "track_error",
           "ControllerEntry", "ControllerSet", "save_controllers", "load_controllers", "fit_character",
           "connect", "character_dofs", "reconstruct", "lag_seconds", "write_report", "format_table", "summary_line"]
