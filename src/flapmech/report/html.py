"""A small, dependency-free builder for one self-contained HTML report.

A :class:`Page` holds numbered sections with a table of contents, tables, figures embedded as
base64 PNG and *reported numbers*. Every reported number goes through :meth:`Page.num`, which
stores the SI value in the page's nested ``summary`` dict (what becomes ``summary.json``) and
prints it, scaled to a display unit, inside ``<span class="num" data-key=...>``. The page and
the JSON therefore cannot disagree, and a test can check what a reader sees against the JSON.
"""

from __future__ import annotations

import base64
import html
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Page", "Section", "esc", "format_number", "pretty_unit", "set_nested", "get_nested"]


def esc(text) -> str:
    """HTML-escape ``text`` (quotes included)."""
    return html.escape(str(text), quote=True)


_SUPERSCRIPT_MINUS = "\u2212"


def format_number(x: float, sig: int = 3, trim: bool = False) -> str:
    """``x`` to ``sig`` significant digits, as HTML: fixed notation for 1e-3 <= |x| < 1e5, else
    ``m&times;10<sup>e</sup>``. Minus signs are ASCII so the text parses back with ``float``.
    ``trim`` drops trailing zeros of the fixed notation (for values quoted from the paper)."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    if isinstance(x, bool):
        return str(x).lower()
    if isinstance(x, int) and abs(x) < 10**6:
        return str(x)
    x = float(x)
    if x == 0.0:
        return "0"
    e = math.floor(math.log10(abs(x)))
    if -3 <= e < 5:
        decimals = max(sig - 1 - e, 0)
        text = f"{x:.{decimals}f}"
        if trim and "." in text:
            text = text.rstrip("0").rstrip(".")
        return text
    m = x / 10.0**e
    if round(abs(m), sig - 1) >= 10.0:  # 9.996e-6 at 3 digits is 1.00e-5
        e += 1
        m = x / 10.0**e
    return f"{m:.{sig - 1}f}&times;10<sup>{e}</sup>"


def pretty_unit(unit: str) -> str:
    """``"N*m/rad**3"`` -> ``"N m/rad³"``; ``"1"`` -> ``""``."""
    if unit in ("", "1"):
        return ""
    if unit == "deg":
        return "\u00b0"
    return unit.replace("**2", "\u00b2").replace("**3", "\u00b3").replace("*", "\u2009")


def set_nested(d: dict, dotted: str, value) -> None:
    """``d["a"]["b"]["c"] = value`` for ``dotted = "a.b.c"``, creating the inner dicts."""
    *heads, last = dotted.split(".")
    for h in heads:
        d = d.setdefault(h, {})
        if not isinstance(d, dict):
            raise KeyError(f"{dotted}: {h} is already a value")
    d[last] = value


def get_nested(d: dict, dotted: str):
    """The value at ``dotted`` in nested dicts (``KeyError`` if absent)."""
    for h in dotted.split("."):
        d = d[h]
    return d


def _slug(text: str) -> str:
    s = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return s or "section"


@dataclass
class Section:
    """One ``<section>`` of the page; add content with the methods, in reading order."""

    page: "Page"
    id: str
    title: str
    number: int
    parts: list[str] = field(default_factory=list)

    def p(self, inner_html: str) -> "Section":
        """A paragraph; ``inner_html`` is inserted as is (escape user text with :func:`esc`)."""
        self.parts.append(f"<p>{inner_html}</p>")
        return self

    def note(self, inner_html: str, kind: str = "info") -> "Section":
        """A highlighted box (``kind`` = info | pending | warning)."""
        self.parts.append(f"<div class='note {esc(kind)}'>{inner_html}</div>")
        return self

    def raw(self, fragment: str) -> "Section":
        self.parts.append(fragment)
        return self

    def table(self, header: list[str], rows: list[list[str]], *, caption: str | None = None,
              cls: str = "") -> "Section":
        """A table; header cells are escaped, body cells are HTML."""
        out = [f"<div class='table-wrap'><table class='{esc(cls)}'>"]
        if caption:
            out.append(f"<caption>{caption}</caption>")
        out.append("<thead><tr>" + "".join(f"<th>{esc(h)}</th>" for h in header) + "</tr></thead><tbody>")
        for row in rows:
            out.append("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>")
        out.append("</tbody></table></div>")
        self.parts.append("".join(out))
        return self

    def figure(self, png: Path, caption_html: str, alt: str, paper_figure: str | None = None) -> "Section":
        """Embed ``png`` as a base64 data URI with a numbered caption (naming the paper's figure
        it reproduces, if any)."""
        self.page._n_figures += 1
        data = base64.b64encode(Path(png).read_bytes()).decode("ascii")
        fid = f"figure-{self.page._n_figures}"
        paper = f" (the paper's Fig. {esc(paper_figure)})" if paper_figure else ""
        self.parts.append(
            f"<figure id='{fid}'><img alt='{esc(alt)}' src='data:image/png;base64,{data}'>"
            f"<figcaption><b>Figure {self.page._n_figures}{paper}.</b> {caption_html} "
            f"<span class='file'>(figures/{esc(Path(png).name)}, .svg)</span></figcaption></figure>")
        return self


class Page:
    """The report: title, sections, a table of contents and the summary of reported numbers."""

    def __init__(self, title: str, subtitle_html: str = ""):
        self.title = title
        self.subtitle_html = subtitle_html
        self.sections: list[Section] = []
        self.summary: dict = {}
        self._n_figures = 0
        self._keys: set[str] = set()

    def section(self, title: str, id: str | None = None) -> Section:
        sec = Section(self, id or _slug(title), title, len(self.sections) + 1)
        self.sections.append(sec)
        return sec

    def store(self, key: str, value) -> None:
        """Put ``value`` (SI) into the summary at the dotted ``key`` without printing it."""
        set_nested(self.summary, key, _plain(value))

    def num(self, key: str, value, unit: str = "", *, scale: float = 1.0, sig: int = 3,
            store: bool = True, trim: bool = False) -> str:
        """Store the SI ``value`` at ``key`` and return it printed as ``value * scale`` ``unit``.

        ``unit`` is the display unit (e.g. ``"mN"`` with ``scale=1e3`` for a value in N).
        A key may be printed several times but must then hold the same value.
        """
        if store:
            if key in self._keys:
                old = get_nested(self.summary, key)
                if old != _plain(value):
                    raise ValueError(f"summary key {key} printed with two values: {old!r}, {value!r}")
            else:
                self.store(key, value)
                self._keys.add(key)
        if isinstance(value, (bool, str)) or value is None:
            text = esc(value)
        elif isinstance(value, int) and scale == 1.0:
            text = format_number(value, sig)
        else:
            text = format_number(float(value) * scale, sig, trim)
        u = pretty_unit(unit)
        sep = "" if u in ("\u00b0", "%") else "\u00a0"
        unit_html = f"{sep}<span class='unit'>{esc(u)}</span>" if u else ""
        return (f"<span class='num' data-key='{esc(key)}' data-scale='{scale!r}'>{text}</span>"
                f"{unit_html}")

    def render(self) -> str:
        toc = "".join(f"<li><a href='#{esc(s.id)}'>{esc(s.title)}</a></li>" for s in self.sections)
        body = []
        for s in self.sections:
            body.append(f"<section id='{esc(s.id)}'><h2><span class='secno'>{s.number}</span> "
                        f"{esc(s.title)} <a class='anchor' href='#{esc(s.id)}' aria-label='link'>#</a>"
                        f"</h2>{''.join(s.parts)}<p class='top'><a href='#contents'>contents</a></p></section>")
        return (
            "<!doctype html>\n<html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{esc(self.title)}</title><style>{CSS}</style></head><body>\n"
            f"<header><h1>{esc(self.title)}</h1><div class='subtitle'>{self.subtitle_html}</div></header>\n"
            f"<nav id='contents'><h2>Contents</h2><ol>{toc}</ol></nav>\n<main>\n"
            + "\n".join(body) + "\n</main></body></html>\n"
        )


def _plain(value):
    """JSON-ready: numpy scalars to Python, non-finite floats to None."""
    try:
        import numpy as np

        if isinstance(value, np.generic):
            value = value.item()
    except ImportError:  # pragma: no cover
        pass
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


CSS = """
:root{--ink:#1d2530;--muted:#5b6675;--line:#d9dee5;--accent:#1f5fa8;--bg:#fbfcfd;
 --ok:#1b7f3b;--okbg:#e5f4ea;--bad:#a35200;--badbg:#fdf0e1;--pend:#566270;--pendbg:#eceff3}
*{box-sizing:border-box}
html{scroll-behavior:smooth}
body{margin:0;background:var(--bg);color:var(--ink);
 font:16px/1.55 system-ui,-apple-system,"Segoe UI",Roboto,"DejaVu Sans",sans-serif}
header,nav,main{max-width:62rem;margin:0 auto;padding:0 1.25rem}
header{padding-top:2rem;border-bottom:3px solid var(--accent);padding-bottom:1rem}
h1{font-size:1.9rem;margin:0 0 .4rem;line-height:1.2}
.subtitle{color:var(--muted)}
nav{margin-top:1.2rem}
nav h2{font-size:1.1rem;margin:.5rem 0}
nav ol{columns:2;column-gap:2.5rem;margin:0;padding-left:1.4rem}
nav li{margin:.15rem 0}
section{margin:2.2rem auto;padding-top:.5rem;border-top:1px solid var(--line)}
h2{font-size:1.45rem;margin:.6rem 0 .8rem}
h3{font-size:1.15rem;margin:1.4rem 0 .5rem}
h4{font-size:1rem;margin:1.1rem 0 .4rem}
.secno{color:var(--accent);margin-right:.35rem}
a{color:var(--accent);text-decoration:none}
a:hover{text-decoration:underline}
a.anchor{color:var(--line);font-size:.9em;margin-left:.3rem}
section:hover a.anchor{color:var(--muted)}
p.top{text-align:right;font-size:.85rem;margin:.3rem 0 0}
figure{margin:1.2rem 0;text-align:center}
figure img{max-width:100%;height:auto;border:1px solid var(--line);background:#fff;border-radius:4px}
figcaption{font-size:.92rem;color:var(--muted);margin-top:.4rem;text-align:left}
figcaption .file{font-size:.8rem}
.table-wrap{overflow-x:auto;margin:.9rem 0}
table{border-collapse:collapse;font-size:.92rem;background:#fff;min-width:50%}
caption{text-align:left;font-weight:600;padding:.3rem 0;color:var(--muted)}
th,td{border:1px solid var(--line);padding:.3rem .6rem;vertical-align:top;text-align:left}
thead th{background:#eef2f7}
tbody tr:nth-child(even){background:#f7f9fb}
td .num{font-variant-numeric:tabular-nums}
code{font-family:ui-monospace,"DejaVu Sans Mono",monospace;font-size:.88em;background:#eef1f5;
 padding:.05rem .25rem;border-radius:3px}
.note{border-left:4px solid var(--accent);background:#eef4fb;padding:.6rem .9rem;margin:1rem 0;border-radius:3px}
.note.pending{border-color:var(--pend);background:var(--pendbg)}
.note.warning{border-color:var(--bad);background:var(--badbg)}
.status{display:inline-block;padding:0 .45rem;border-radius:1rem;font-size:.82rem;font-weight:600}
.status.agrees,.status.reproduced{color:var(--ok);background:var(--okbg)}
.status.input,.status.enforced{color:var(--muted);background:#eef1f5}
.status.differs{color:var(--bad);background:var(--badbg)}
.status.pending{color:var(--pend);background:var(--pendbg)}
.discrepancies ol>li{margin:.6rem 0}
.discrepancies li:target{background:#fff6d6;outline:2px solid #f0d77b}
.eq{font-family:ui-monospace,"DejaVu Sans Mono",monospace;font-size:.9em}
@media print{nav ol{columns:1}a.anchor,p.top{display:none}section{break-inside:avoid-page}}
"""
