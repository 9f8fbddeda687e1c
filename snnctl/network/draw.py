"""Draw a network graph in the manner of the paper's Fig. 2B.

The desired angle θd enters on the left and meets the fed-back angle θ; the + bus runs along the top and the
− bus along the bottom, each from its eN(s) through their connections (facilitating ones drawn thick, with a
PSI neuron above or below when range adaptation is on) to the MN pool, whose spikes move θ on the right. The
speed feedback neuron dN takes θ's derivative and inhibits the bus's eN (a bar-ended line).

>>> import matplotlib; matplotlib.use("Agg")
>>> from snnctl.lang import genome_to_word
>>> from snnctl.network.graph import word_to_graph
>>> fig = draw_graph(word_to_graph(genome_to_word([1, 1, 1, 1, 1, 50, 50])))
>>> len(fig.axes)
1
"""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

if TYPE_CHECKING:
    import networkx as nx
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    from snnctl._types import StrPath

__all__ = ["draw_graph", "save_drawing"]

_COLOURS = {"eN": "#4c72b0", "dN": "#55a868", "PSI": "#c44e52", "MN": "#8172b2", "input": "#dddddd",
            "joint": "#dddddd"}
_MAX_DRAWN_MN = 6


def _circle(ax: Axes, xy: tuple[float, float], kind: str, label: str, r: float = 0.22) -> None:
    from matplotlib.patches import Circle

    ax.add_patch(Circle(xy, r, facecolor=_COLOURS[kind], edgecolor="black", lw=1, zorder=3))
    ax.text(*xy, label, ha="center", va="center", fontsize=8, color="white" if kind in ("eN", "dN", "PSI", "MN")
            else "black", zorder=4)


def _arrow(ax: Axes, a: tuple[float, float], b: tuple[float, float], *, inhibitory: bool = False, lw: float = 1.0,
           ls: str = "-", color: str = "black") -> None:
    style = "-[" if inhibitory else "-|>"
    ax.annotate("", xy=b, xytext=a, arrowprops=dict(arrowstyle=style, lw=lw, ls=ls, color=color,
                                                    shrinkA=9, shrinkB=9), zorder=2)


def draw_graph(G: nx.DiGraph, *, ax: Axes | None = None, title: str | None = None) -> Figure:
    """Draw ``G`` and return the matplotlib Figure (:class:`~snnctl.errors.GraphError` for a malformed graph).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> from snnctl.network import genome_graph
    >>> fig = draw_graph(genome_graph([1, 0, 1, 1, 0, 5, 5]))
    >>> fig.axes[0].get_title()
    'genome [1, 0, 1, 1, 0, 5, 5]'
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    from snnctl.network.check import check_graph

    check_graph(G)

    if ax is None:
        fig, ax = plt.subplots(figsize=(7.5, 6.2))
        fig.subplots_adjust(left=0.02, right=0.98, top=0.94, bottom=0.16)  # room for the legend below
    else:
        fig = cast("Figure", ax.figure)
    ax.set_aspect("equal")
    ax.axis("off")
    _circle(ax, (0.0, 0.0), "input", "θd")
    ax.text(0.9, 0.0, "Σ", ha="center", va="center", fontsize=14)
    _arrow(ax, (0.0, 0.0), (0.9, 0.0))
    _circle(ax, (7.0, 0.0), "joint", "θ")
    for bus, y0 in (("+", 2.0), ("-", -2.0)):
        sgn = 1 if bus == "+" else -1
        ens = sorted((n for n, d in G.nodes(data=True) if d.get("bus") == bus and d["kind"] == "eN"),
                     key=lambda n: G.nodes[n]["index"])
        mns = sorted((n for n, d in G.nodes(data=True) if d.get("bus") == bus and d["kind"] == "MN"),
                     key=lambda n: G.nodes[n]["index"])
        n_mn = len(mns)
        drawn = min(n_mn, _MAX_DRAWN_MN)
        mn_ys = [y0 + sgn * (0.42 * (k - (drawn - 1) / 2)) for k in range(drawn)]
        for k, y in enumerate(mn_ys):
            _circle(ax, (5.0, y), "MN", "MN", r=0.2)
            _arrow(ax, (5.0, y), (7.0, 0.0), lw=0.6)
        # the pool size above the + pool and below the - pool, clear of the arrows to θ
        edge = max(mn_ys) if sgn > 0 else min(mn_ys)
        ax.text(5.0, edge + sgn * 0.42, f"{n_mn} MN" if n_mn > 1 else "1 MN", fontsize=8, ha="center",
                va="center")
        en_ys = [y0 + sgn * 0.7 * (i - (len(ens) - 1) / 2) for i in range(len(ens))]
        for en, y in zip(ens, en_ys):
            _circle(ax, (2.2, y), "eN", "eN")
            _arrow(ax, (0.9, 0.0), (2.2, y))
            motor = [d for _, _, d in G.out_edges(en, data=True) if d["kind"] == "motor"]
            fac = any(d["fac"] for d in motor)
            psi = next((d["psi"] for d in motor if d["psi"]), None)
            for my in mn_ys:
                _arrow(ax, (2.2, y), (5.0, my), lw=2.2 if fac else 0.8, color="#dd8452" if fac else "black")
            if psi:
                py = y + sgn * 1.0
                _circle(ax, (3.6, py), "PSI", "PSI")
                _arrow(ax, (2.2, y), (3.6, py), lw=0.8)
                _arrow(ax, (3.6, py), (3.8, y0 + sgn * 0.15), inhibitory=True, lw=1.2, ls="--", color="#c44e52")
        dn = f"{bus}/dN"
        if dn in G:
            dy = y0 - sgn * 0.95
            _circle(ax, (3.6, dy), "dN", "dN")
            _arrow(ax, (7.0, 0.0), (3.6, dy), lw=0.8, ls=":")
            for en, y in zip(ens, en_ys):
                _arrow(ax, (3.6, dy), (2.2, y), inhibitory=True, lw=1.0, color="#55a868")
        ax.text(-0.3, y0, f"bus {bus.replace('-', '−')}", fontsize=10, ha="left", va="center", fontweight="bold")
    # the feedback loop: θ back to the comparison with θd
    ax.annotate("", xy=(0.9, -0.25), xytext=(7.0, -0.25), arrowprops=dict(arrowstyle="-|>", lw=1.0, ls="--",
                connectionstyle="arc3,rad=0.0", shrinkA=9, shrinkB=4), zorder=1)
    ax.text(4.0, -0.05, "θ fed back", fontsize=7, ha="center", va="bottom", style="italic")
    genome = G.graph.get("genome")
    ax.set_title(title or (f"genome {genome}" if genome else "word (no genome)"), fontsize=10)
    ax.set_xlim(-0.6, 7.6)
    ax.set_ylim(-3.9, 3.9)
    kinds = {d["kind"] for _, d in G.nodes(data=True)}
    motor = [d for _, _, d in G.edges(data=True) if d["kind"] == "motor"]
    _legend(ax, dn="dN" in kinds, psi=any(d["psi"] for d in motor), fac=any(d["fac"] for d in motor))
    return fig


def _legend(ax: Axes, *, dn: bool = True, psi: bool = True, fac: bool = True) -> None:
    """The neuron kinds and connection types drawn, below the drawing (outside the axes, so over nothing)."""
    from matplotlib.lines import Line2D

    def dot(kind: str, label: str) -> Line2D:
        return Line2D([], [], ls="", marker="o", ms=9, mfc=_COLOURS[kind], mec="black", label=label)

    handles = [dot("eN", "eN: error neuron"), dot("MN", "MN: motor neuron")]
    handles += [dot("dN", "dN: speed (dθ/dt) neuron")] if dn else []
    handles += [dot("PSI", "PSI: range adaptation")] if psi else []
    handles += [Line2D([], [], color="black", lw=1.0, label="excitatory synapse")]
    handles += [Line2D([], [], color="#dd8452", lw=2.2, label="facilitating synapse")] if fac else []
    handles += [Line2D([], [], color="#c44e52", lw=1.2, ls="--", label="presynaptic inhibition")] if psi else []
    handles += [Line2D([], [], color="#55a868", lw=1.0, label="inhibition of eN by dN"),
                Line2D([], [], color="black", lw=0.8, ls=":", label="θ to dN")] if dn else []
    handles += [Line2D([], [], color="black", lw=1.0, ls="--", label="θ fed back to Σ")]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=3, fontsize=7,
              frameon=False, handlelength=2.2, columnspacing=1.2)


def save_drawing(G: nx.DiGraph, path: StrPath, *, title: str | None = None, dpi: float = 120) -> None:
    """Draw ``G`` and write a PNG atomically.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from snnctl.network import genome_graph
    >>> d = tempfile.TemporaryDirectory()
    >>> p = pathlib.Path(d.name) / "b1.png"
    >>> save_drawing(genome_graph([0, 0, 0, 0, 0, 1, 1]), p, dpi=20)
    >>> p.read_bytes()[1:4]
    b'PNG'
    >>> d.cleanup()
    """
    import io

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from snnctl._io import atomic_write_bytes

    fig = draw_graph(G, title=title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
