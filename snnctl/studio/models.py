"""Request and response models of the studio's web API (pydantic; they make the OpenAPI schema).

Angles are radians, times seconds on the clip clock (0 at the first frame).
Sizes are bounded here so that no request can make the server allocate much.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, field_validator

__all__ = ["MAX_TRIGGERS", "MAX_WORD_CHARS", "MAX_BODY_BYTES", "JointModel", "MotionModel", "DofSummary",
           "StateModel", "DofDetail", "TriggersRequest", "WordRequest", "RetrainRequest", "UndoResult",
           "SessionResult", "RevisionModel", "ErrorModel", "WordErrorModel", "HealthModel", "MAX_FF_PATHS",
           "MAX_NEURONS", "MAX_SYNAPSES", "FitAllModel", "FitAllRequest", "SaveAsRequest"]

MAX_TRIGGERS = 2000
MAX_WORD_CHARS = 20_000
MAX_BODY_BYTES = 2_000_000
"""Largest request body accepted (a controller file upload is the largest legitimate one)."""
MAX_FF_PATHS = 32
"""Most feed-forward paths per bus of a word the studio simulates (the paper's genomes have at most 3)."""
MAX_NEURONS = 2_200
"""Most neurons of a word's network the studio simulates (two pools of 1,000 motor neurons and their paths)."""
MAX_SYNAPSES = 20_000
"""Most motor synapses (feed-forward paths × pool size, summed over both buses) the studio simulates."""

Finite = Annotated[float, Field(allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class ErrorModel(BaseModel):
    detail: str


class WordErrorModel(BaseModel):
    detail: str
    line: int
    column: int
    context: str
    expected: list[str]
    label: str | None = None


class HealthModel(BaseModel):
    ok: bool
    motion: str
    engine: str
    warm: bool = Field(description="the simulator is compiled and a first search has run")
    warm_note: str


class RevisionModel(BaseModel):
    """Bumped by every change of the shared state; tabs poll it to notice edits made elsewhere."""

    revision: int


class JointModel(BaseModel):
    name: str
    parent: str | None
    offset: tuple[float, float, float]
    channels: list[str]
    end_site: bool
    dofs: list[str]


class MotionModel(BaseModel):
    """The loaded clip: skeleton and per-frame reference angles (``angles[frame][dof]``)."""

    name: str
    fps: float
    duration: float
    times: list[float]
    dof_names: list[str]
    joints: list[JointModel]
    rotation_orders: dict[str, str]
    angles: list[list[float]]
    root_positions: list[list[float]]


class DofSummary(BaseModel):
    dof: str
    has_controller: bool
    error: float | None
    n_triggers: int
    generation: int
    stale: bool


class StateModel(BaseModel):
    """Every DOF's status and the reconstruction (``angles[frame][dof]``).

    A DOF without a controller follows the reference in ``angles``; ``fitted``
    says which DOFs are reconstructed.
    """

    revision: int
    dofs: list[DofSummary]
    fitted: list[str]
    angles: list[list[float]]
    can_undo: bool
    controllers_path: str | None
    started_from: str | None = Field(default=None, description="the controller file the studio started from")
    dt: float = Field(description="the model's time step (s), from the model parameters in use")


class DofDetail(BaseModel):
    """One DOF, for the plot: reference, triggers, the controller's drive (target) and reconstruction."""

    dof: str
    revision: int
    generation: int
    times: list[float]
    reference: list[float]
    trigger_times: list[float]
    trigger_values: list[float]
    target: list[float]
    has_controller: bool
    stale: bool
    word: str | None
    genome: list[int] | None
    error: float | None
    n_evaluated: int
    theta: list[float] | None
    plot_t: list[float] | None
    plot_theta: list[float] | None
    seconds: float | None = None
    stopped: str = Field(default="",
                         description="why the last fit ended: eps, limit, exhausted, time (budget), cancelled")
    can_undo: bool
    gain: float = Field(default=1.0, description="the controller's drive gain (a continuous gene)")
    speed: float = Field(default=1.0, description="the controller's pool speed (a continuous gene)")
    scale: float | None = Field(default=None, description="radians per controller unit")
    drive: str = Field(default="staircase", description="the drive the target is: staircase, ease, pchip or linear")
    lead: float = Field(default=0.0, description="how far ahead (s) the drive reads its interpolant")
    ease: list[float] | None = Field(default=None, description="the ease drive's tangents (leaving a key, "
                                                                "reaching the next) in units of the segment's "
                                                                "mean speed: one pair for every segment, or the "
                                                                "rising segments' pair then the falling ones'; "
                                                                "null for the other drives")
    measures: dict[str, dict[str, float | None]] | None = Field(
        default=None, description="per method (snn, cubic, pchip, linear): per-sample ERR, velocity error, "
                                  "peak-speed timing error and SPARC distance (docs/motion.md, Realism)")


class TriggersRequest(_Strict):
    """New trigger points for a DOF: times (s) and, optionally, values (rad; default: the reference there)."""

    times: list[Finite] = Field(min_length=1, max_length=MAX_TRIGGERS)
    values: list[Finite] | None = Field(default=None, max_length=MAX_TRIGGERS)

    @field_validator("values")
    @classmethod
    def _same_length(cls, v, info):
        times = info.data.get("times")
        if v is not None and times is not None and len(v) != len(times):
            raise ValueError(f"values has {len(v)} entries but times has {len(times)}; give one value per time")
        return v


class WordRequest(_Strict):
    text: str = Field(min_length=1, max_length=MAX_WORD_CHARS)


class RetrainRequest(_Strict):
    """Options of one retrain (Algorithm 2 for one DOF, with its current triggers)."""

    limit: int = Field(default=270, ge=1, le=270, description="most controllers evaluated (§4.7: 270)")
    eps: float | None = Field(default=None, ge=0.0, le=1.0, allow_inf_nan=False,
                              description="stop at this ERR (default: the session's search's: refine 0, so it "
                                          "uses its budget; paper 0.08)")
    seed: int = Field(default=0, ge=0, le=2**31 - 1)
    seconds: float | None = Field(default=None, gt=0.0, le=60.0, allow_inf_nan=False,
                                  description="time budget (s); default: the server's (0.9 s)")


class UndoResult(BaseModel):
    dof: str
    revision: int
    can_undo: bool


class SessionResult(BaseModel):
    path: str | None
    n_controllers: int
    revision: int



class FitAllRequest(_Strict):
    seed: int = Field(default=0, ge=0, le=2**31 - 1)


class FitAllModel(BaseModel):
    """Progress of fitting every DOF (Algorithm 2 per DOF, one after the other)."""

    running: bool
    done: int
    total: int
    current: str | None
    fitted: list[str]
    skipped: dict[str, str]
    stopped: str = Field(description="'' while running; then done, cancelled or error: ...")


class SaveAsRequest(_Strict):
    """Save the session under a new file name, next to the studio's controller file."""

    name: str = Field(min_length=6, max_length=125, pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*\.json$",
                      examples=["walk.edited.controllers.json"])
    overwrite: bool = False
