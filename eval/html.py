"""``index.html``: the leaderboard as one self-contained web page (no network, no other file needed).

The page holds a table sortable by any column (click a header; numbers sort as numbers, n/a
last) with each agent's kind, env, score and interval and its per-scenario scores; the board's
figures; and one short animation per agent (the first episode of ``step``, a few seconds, drawn
by :mod:`eval.video`). Images are embedded as ``data:`` URIs and the sorting is a few lines of
inline JavaScript, so the file can be mailed, attached to CI or opened from disk.
"""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from baselines.protocol import Agent

__all__ = ["ANIMATION_SCENARIO", "ANIMATION_SECONDS", "board_html", "write_animations"]

#: Scenario and length (simulated s) of each agent's animation on the page.
ANIMATION_SCENARIO = "step"
ANIMATION_SECONDS = 4.0
_FPS = 10

_SORT_JS = """
document.querySelectorAll("table.board th").forEach((th, col) => {
  th.addEventListener("click", () => {
    const body = th.closest("table").tBodies[0];
    const up = th.dataset.order !== "asc";
    th.closest("tr").querySelectorAll("th").forEach(h => delete h.dataset.order);
    th.dataset.order = up ? "asc" : "desc";
    const key = tr => {
      const text = tr.cells[col].dataset.sort ?? tr.cells[col].textContent.trim();
      const num = parseFloat(text);
      return Number.isNaN(num) ? text : num;
    };
    const rows = Array.from(body.rows);
    rows.sort((a, b) => {
      const x = key(a), y = key(b);
      if (typeof x !== typeof y) return typeof x === "number" ? -1 : 1;  // n/a last
      const c = typeof x === "number" ? x - y : String(x).localeCompare(String(y));
      return up ? c : -c;
    });
    rows.forEach(r => body.appendChild(r));
  });
});
// index.html#sort=<column> opens the page sorted by that column (a link to, say, the push ranking).
const wanted = decodeURIComponent(location.hash.replace(/^#sort=/, ""));
document.querySelectorAll("table.board th").forEach(th => { if (th.textContent === wanted) th.click(); });
"""

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em; color: #222; }
table.board { border-collapse: collapse; font-size: 14px; }
table.board th, table.board td { border: 1px solid #ccc; padding: 3px 8px; text-align: right; }
table.board th { background: #eee; cursor: pointer; user-select: none; }
table.board th[data-order="asc"]::after { content: " \\25B2"; }
table.board th[data-order="desc"]::after { content: " \\25BC"; }
table.board td.name, table.board td.kind, table.board td.env { text-align: left; }
.figures img { max-width: 100%; margin: 1em 0; }
.animations { display: flex; flex-wrap: wrap; gap: 1em; }
.animations figure { margin: 0; }
"""


def _data_uri(data: bytes, mime: str) -> str:
    return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


def _num(value: Any, digits: int = 3) -> str:
    return "n/a" if value is None else f"{value:.{digits}f}"


def _table(document: Mapping[str, Any]) -> str:
    rows = document["rows"]
    scenarios = list(dict.fromkeys(s for r in rows for s in r.get("scenarios", {})))
    head = ["rank", "agent", "kind", "env", "score", "95 % CI", *scenarios]
    out = ['<table class="board"><thead><tr>', *(f"<th>{html.escape(h)}</th>" for h in head), "</tr></thead><tbody>"]
    for rank, r in enumerate(rows, 1):
        ci = r.get("score_ci")
        cells = [
            f"<td>{rank}</td>",
            f'<td class="name">{html.escape(str(r["agent"]))}</td>',
            f'<td class="kind">{html.escape(str(r["kind"]))}</td>',
            f'<td class="env">{html.escape(str(r["env_id"]))}</td>',
            f"<td>{_num(r['score'])}</td>",
            f'<td data-sort="{ci[0] if ci else ""}">{f"[{ci[0]:.2f}, {ci[1]:.2f}]" if ci else ""}</td>',
        ]
        for s in scenarios:
            entry = r.get("scenarios", {}).get(s) or {}
            reason = html.escape(str(entry.get("reason") or ""), quote=True)
            cells.append(f'<td title="{reason}">{_num(entry.get("score"))}</td>')
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def write_animations(agents: Sequence[str | Agent], names: Sequence[str]) -> dict[str, bytes]:
    """A short GIF per agent or agent spec (``ANIMATION_SCENARIO``, ``ANIMATION_SECONDS``); one that fails is left out."""
    from PIL import Image

    from eval.video import render_frames

    out: dict[str, bytes] = {}
    for agent, name in zip(agents, names, strict=True):
        try:
            frames = render_frames(agent, ANIMATION_SCENARIO, fps=_FPS, seconds=ANIMATION_SECONDS)
        except Exception:  # its board row already says why it failed; the page goes on
            continue
        images = [Image.fromarray(f) for f in frames]
        buf = io.BytesIO()
        images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=1000 // _FPS, loop=0)
        out[name] = buf.getvalue()
    return out


def board_html(
    document: Mapping[str, Any],
    figures: Sequence[Path] = (),
    animations: Mapping[str, bytes] | None = None,
    title: str = "segway-gym leaderboard",
) -> str:
    """The page (see the module docstring) of a board ``document`` (``leaderboard.json``'s layout)."""
    man = document.get("manifest", {})
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        "<p>Score = J(MRAC) / J(agent), the geometric mean over scenarios: MRAC = 1, higher is better. "
        "Click a column header to sort (or open <code>index.html#sort=push</code>). Hover a scenario cell "
        "for the reason of an n/a.</p>",
        _table(document),
    ]
    if animations:
        parts.append(f"<h2>Rollouts: the first episode of {ANIMATION_SCENARIO}, {ANIMATION_SECONDS:g} s</h2>")
        parts.append('<div class="animations">')
        for name, gif in animations.items():
            label = html.escape(name)
            parts.append(
                f'<figure><img src="{_data_uri(gif, "image/gif")}" alt="{label} on {ANIMATION_SCENARIO}">'
                f"<figcaption>{label}</figcaption></figure>"
            )
        parts.append("</div>")
    if figures:
        parts.append('<h2>Figures</h2><div class="figures">')
        for fig in figures:
            parts.append(f'<img src="{_data_uri(fig.read_bytes(), "image/png")}" alt="{html.escape(fig.stem)}">')
        parts.append("</div>")
    generated = html.escape(str(man.get("generated_utc", "")))
    parts.append(f"<p><small>Generated {generated}; commit {html.escape(str(man.get('commit', '')))}.</small></p>")
    parts.append(f"<script>{_SORT_JS}</script></body></html>")
    return "\n".join(parts) + "\n"
