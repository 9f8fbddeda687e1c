"""Controller words as plain data, and their canonical text.

A :class:`Word` is what a derivation of ``grammar/snnctl.lark`` means: two buses, each with one or more
feed-forward paths (an eN and its connection to the pool), an optional speed feedback path (a dN) and a pool
of motor neurons. Positions (line, column) of the text a part came from are kept for error messages and graph
nodes but take no part in equality.

Examples
--------
>>> from snnctl.lang.word import Word, Bus, FfPath, Syn
>>> w = Word(Bus("+", (FfPath(Syn(fac=True)),), None, 15), Bus("-", (FfPath(),), None, 15))
>>> print(format_word(w, layout="line"))
net theta_d -> theta { bus + { ff eN => syn fac MN[15] } bus - { ff eN => syn MN[15] } }
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Syn", "FfPath", "FbPath", "Bus", "Word", "format_word"]


@dataclass(frozen=True)
class Syn:
    """A connection: static (no flags), facilitating (``fac``, Eq. 3) and/or range-adapting (``adapt``, Eq. 4).

    Examples
    --------
    >>> Syn(fac=True)
    Syn(fac=True, adapt=False)
    >>> Syn() == Syn(False, False)
    True
    """

    fac: bool = False
    adapt: bool = False

    @property
    def dynamic(self) -> bool:
        """Whether the connection is facilitating or range-adapting (not static).

        Examples
        --------
        >>> Syn().dynamic, Syn(adapt=True).dynamic
        (False, True)
        """
        return self.fac or self.adapt


@dataclass(frozen=True)
class FfPath:
    """A feed-forward pathway: one eN (rule 11) and its connection to the bus's MN pool.

    Examples
    --------
    >>> FfPath(Syn(adapt=True)).syn.adapt
    True
    >>> FfPath(pos=(3, 9)) == FfPath()
    True
    """

    syn: Syn = Syn()
    pos: tuple[int, int | None] | None = field(default=None, compare=False)


@dataclass(frozen=True)
class FbPath:
    """The speed feedback pathway: a dN carrying the derivative of θ, with a static connection (rule 8).

    Examples
    --------
    >>> FbPath(pos=(5, 9)) == FbPath()
    True
    """

    pos: tuple[int, int | None] | None = field(default=None, compare=False)


@dataclass(frozen=True)
class Bus:
    """One of the two parallel buses; ``sign`` is ``"+"`` (increases θ) or ``"-"`` (decreases θ).

    Examples
    --------
    >>> b = Bus("+", ff=(FfPath(), FfPath(Syn(fac=True))), pool=10)
    >>> len(b.ff), b.fb is None, b.pool
    (2, True, 10)
    """

    sign: str
    ff: tuple[FfPath, ...] = (FfPath(),)
    fb: FbPath | None = None
    pool: int = 1
    pos: tuple[int, int | None] | None = field(default=None, compare=False)
    pool_pos: tuple[int, int | None] | None = field(default=None, compare=False)


@dataclass(frozen=True)
class Word:
    """A controller: the + bus and the − bus (rule 2).

    Examples
    --------
    >>> w = Word(Bus("+", fb=FbPath(), pool=15), Bus("-", fb=FbPath(), pool=15))
    >>> print(format_word(w, layout="line"))
    net theta_d -> theta { bus + { ff eN => syn fb dN => syn MN[15] } bus - { ff eN => syn fb dN => syn MN[15] } }
    """

    plus: Bus
    minus: Bus

    @property
    def buses(self) -> tuple[Bus, Bus]:
        """The two buses, + then −.

        Examples
        --------
        >>> w = Word(Bus("+", pool=5), Bus("-"))
        >>> [(b.sign, b.pool) for b in w.buses]
        [('+', 5), ('-', 1)]
        """
        return (self.plus, self.minus)


def _syn_text(syn: Syn) -> str:
    return " ".join(["syn"] + (["fac"] if syn.fac else []) + (["adapt"] if syn.adapt else []))


def _bus_lines(bus: Bus) -> list[str]:
    lines = [f"ff eN => {_syn_text(p.syn)}" for p in bus.ff]
    if bus.fb is not None:
        lines.append("fb dN => syn")
    lines.append(f"MN[{bus.pool}]")
    return lines


def format_word(word: Word, *, layout: str = "block") -> str:
    """Return the canonical text of ``word``.

    Parameters
    ----------
    word : Word
    layout : {"block", "line"}
        ``"block"``: one statement per line, four-space indents (the form of files);
        ``"line"``: the whole word on one line.

    Returns
    -------
    str
        Text that :func:`snnctl.lang.parse_word` reads back into an equal word.

    Examples
    --------
    >>> w = Word(Bus("+", ff=(FfPath(Syn(fac=True)),)), Bus("-", pool=5))
    >>> print(format_word(w), end="")
    net theta_d -> theta {
        bus + {
            ff eN => syn fac
            MN[1]
        }
        bus - {
            ff eN => syn
            MN[5]
        }
    }
    >>> format_word(w, layout="line")
    'net theta_d -> theta { bus + { ff eN => syn fac MN[1] } bus - { ff eN => syn MN[5] } }'
    """
    if layout == "line":
        buses = " ".join(f"bus {b.sign} {{ {' '.join(_bus_lines(b))} }}" for b in word.buses)
        return f"net theta_d -> theta {{ {buses} }}"
    if layout != "block":
        raise ValueError(f"layout must be 'block' or 'line', not {layout!r}")
    out = ["net theta_d -> theta {"]
    for b in word.buses:
        out.append(f"    bus {b.sign} {{")
        out.extend(f"        {line}" for line in _bus_lines(b))
        out.append("    }")
    out.append("}")
    return "\n".join(out) + "\n"
