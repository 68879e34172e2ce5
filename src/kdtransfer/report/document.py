"""The run report: one list of blocks rendered as Markdown and as a self-contained-ish HTML page.

Blocks are ``(kind, payload)``: ``("h1"|"h2"|"p", text)``, ``("ul", [items])``,
``("table", (header, rows))``, ``("img", (relative path, caption))``. The figures are linked
by relative path, so the report folder can be moved as a whole.
"""

from __future__ import annotations

import html
import math
from pathlib import Path
from typing import Any

from kdtransfer.io.atomic import atomic_file
from kdtransfer.report import table
from kdtransfer.report.logs import RunLog

Block = tuple[str, Any]
CAPTIONS = {
    "fig3_synergies": "Fig. 3 — extracted muscle synergies (top) and their activation curves "
    "(bottom) from the concatenated trials; dashed line: weak → strong.",
    "fig4_human_force": "Fig. 4 — F_h during the weak trials followed by the strong ones.",
    "fig5_force_command": "Fig. 5 — the force commands F̂_weak and F̂_strong (one trial each).",
    "fig6_fh_vs_fr": "Fig. 6 — F_h and F_r for one trial when F̂_weak / F̂_strong was "
    "transferred to the robot.",
    "fig7_fr_weak_strong": "Fig. 7 — F_r under F̂_weak and under F̂_strong (thick: the trials of "
    "Fig. 6).",
    "fig8_paths": "Fig. 8 — robot pen-tip and human fingertip paths on the surface's xy plane.",
    "vaf_curve": "VAF of the NMF reconstruction against the number of synergies (90 % line).",
    "fig6_fh_vs_fr_calibrated": "Fig. 6 with the calibrated α.",
    "fig7_fr_weak_strong_calibrated": "Fig. 7 with the calibrated α.",
    "alpha_comparison": "Mean F_h and mean F_r per trial, paper α against calibrated α.",
}


def _fmt_range(lo: float, hi: float) -> str:
    return f"[{lo:.2f}, {hi:.2f}] N"


def _group_ranges(rs: list[dict[str, Any]], key: str) -> dict[str, tuple[float, float]]:
    out = {}
    for label in dict.fromkeys(r["label"] for r in rs):
        sel = [r for r in rs if r["label"] == label]
        out[label] = (min(r[key + "_min"] for r in sel), max(r[key + "_max"] for r in sel))
    return out


def follow_summary(rs: list[dict[str, Any]]) -> tuple[str, bool]:
    """A sentence on whether F_r follows F̂ (strong above weak), and whether it does."""
    g = table.group_means(rs)
    if not {"weak", "strong"} <= g.keys():
        return "Only one pressing strength was simulated; no weak/strong comparison.", False
    w, s = g["weak"], g["strong"]
    weak_max = max(r["fr_mean"] for r in rs if r["label"] == "weak")
    strong_min = min(r["fr_mean"] for r in rs if r["label"] == "strong")
    separated = bool(strong_min > weak_max)
    ratio = s["fr_mean"] / w["fr_mean"] if w["fr_mean"] > 0 else math.inf
    text = (
        f"Mean F_r: weak {w['fr_mean']:.3f} N, strong {s['fr_mean']:.3f} N (×{ratio:.2f}); "
        f"mean F̂: weak {w['fhat_mean']:.3f} N, strong {s['fhat_mean']:.3f} N; mean F_h: weak "
        f"{w['fh_mean']:.2f} N, strong {s['fh_mean']:.2f} N. "
        + (
            "Every strong trial's mean F_r is above every weak trial's."
            if separated
            else "The weak and strong trials' mean F_r overlap."
        )
    )
    return text, separated


def ratio_summary(variants: dict[str, list[dict[str, Any]]]) -> str:
    """Mean F_r / mean F_h per label and variant: how much of the human force is transferred."""
    parts = []
    for variant, rs in variants.items():
        g = table.group_means(rs)
        ratios = ", ".join(
            f"{label} {v['fr_mean'] / v['fh_mean']:.2f}" for label, v in g.items() if v["fh_mean"]
        )
        parts.append(f"{variant}: {ratios}")
    return "Mean F_r / mean F_h (1 = the human's force reproduced): " + "; ".join(parts) + "."


def build_blocks(run: RunLog, figures: dict[str, str]) -> list[Block]:
    """The report's content (``figures``: name → path relative to the report)."""
    demo, meta = run.demonstration, run.meta
    paper = table.rows(run.trials["paper"])
    curve = ", ".join(f"{100 * v:.1f}" if math.isfinite(v) else "–" for v in demo.vaf_curve)
    fhat = _group_ranges(paper, "fhat")
    blocks: list[Block] = [
        ("h1", "kdtransfer demo — muscle-synergy kinodynamic transfer"),
        (
            "p",
            f"Session: {demo.session or meta.get('session', '?')}. "
            f"{len(demo.labels)} demonstration trials ({', '.join(demo.labels)}); "
            f"simulated: {len(meta.get('trials', []))} trials × {len(run.trials)} "
            f"variant(s) on the MuJoCo Kinova Gen2 at 1 kHz.",
        ),
        ("h2", "1. Synergies and the force command (Figs. 3–5)"),
        (
            "ul",
            [
                f"VAF curve (n = 1…{demo.vaf_curve.size}; –: rank not fitted): {curve} %; "
                f"the rank rule gives n = {demo.n_synergies}.",
                f"Force synergy by eq. (2), argmax_i F_h c_iᵀ: w_{demo.force_synergy + 1}.",
                f"α = {demo.alpha:g}: F̂ ranges "
                + "; ".join(f"{k} {_fmt_range(*v)}" for k, v in fhat.items())
                + " (the paper: F̂_weak within [0, 0.1], F̂_strong within [0, 1.5]).",
                f"Least-squares α fitted to F_h (the paper's future work): "
                f"{demo.alpha_calibrated:.4g} (r = {demo.calibration['r']:.3f}, "
                f"R² = {demo.calibration['r2']:.3f}, RMSE {demo.calibration['rmse']:.3f} N).",
            ],
        ),
    ]
    for name in ("fig3_synergies", "vaf_curve", "fig4_human_force", "fig5_force_command"):
        if name in figures:
            blocks.append(("img", (figures[name], CAPTIONS[name])))
    sentence, _ = follow_summary(paper)
    blocks += [
        ("h2", f"2. The robot with α = {meta['alpha']['paper']:.4g} (Figs. 6–8)"),
        ("table", (list(table.HEADER), table.table_cells(paper))),
        ("p", sentence),
    ]
    for name in ("fig6_fh_vs_fr", "fig7_fr_weak_strong", "fig8_paths"):
        if name in figures:
            blocks.append(("img", (figures[name], CAPTIONS[name])))
    if "calibrated" in run.trials:
        cal = table.rows(run.trials["calibrated"])
        sentence_c, _ = follow_summary(cal)
        blocks += [
            ("h2", f"3. Calibrated α = {meta['alpha']['calibrated']:.4g}"),
            ("table", (list(table.HEADER), table.table_cells(cal))),
            ("p", sentence_c),
            (
                "p",
                ratio_summary({"paper α": paper, "calibrated α": cal}),
            ),
        ]
        for name in (
            "alpha_comparison",
            "fig6_fh_vs_fr_calibrated",
            "fig7_fr_weak_strong_calibrated",
        ):
            if name in figures:
                blocks.append(("img", (figures[name], CAPTIONS[name])))
    videos = meta.get("videos") or {}
    if videos:
        blocks.append(("h2", "Videos of the simulated trials"))
        for key, v in videos.items():
            variant, trial = key.split("/")
            blocks.append(("video", (v["video"], v.get("poster"), f"trial {trial} ({variant})")))
    frames = meta.get("frames") or {}
    if frames or meta.get("frames_unavailable"):
        blocks.append(("h2", "The simulated trials at their first frame"))
    if meta.get("frames_unavailable"):
        blocks.append(("p", f"No frames were rendered: {meta['frames_unavailable']}"))
    for key, path in frames.items():
        variant, trial = key.split("/")
        caption = f"trial {trial} ({variant}), first frame: the arm at its start posture"
        blocks.append(("img", (path, caption)))
    ps = meta.get("phase_settings")
    blocks += [
        ("h2", "Controller settings and notes"),
        (
            "ul",
            [
                "Contact-phase thresholds: "
                + (
                    "the controller's defaults (contact above clip(0.5 F̂, 0.1 N, 0.3 N) for "
                    "5 ticks; lost below max(0.02 N, 0.2 F̂) for 15 ms)."
                    if ps is None
                    else ", ".join(f"{k} = {v:g}" for k, v in ps.items()) + " (user setting)."
                ),
                f"Wall time: retiming {meta.get('retime_wall_s', math.nan):.1f} s, simulation "
                f"{meta.get('simulate_wall_s', math.nan):.1f} s with {meta.get('jobs', 1)} "
                f"process(es); total {meta.get('total_wall_s', math.nan):.1f} s.",
                "Logs: logs/run.json, logs/demonstration.npz, logs/<variant>/trial_NN.npz, "
                "logs/summary_<variant>.csv; the fitted model: model.npz.",
            ],
        ),
    ]
    return blocks


def to_markdown(blocks: list[Block]) -> str:
    out: list[str] = []
    for kind, payload in blocks:
        if kind == "h1":
            out.append(f"# {payload}\n")
        elif kind == "h2":
            out.append(f"## {payload}\n")
        elif kind == "p":
            out.append(f"{payload}\n")
        elif kind == "ul":
            out.append("\n".join(f"- {item}" for item in payload) + "\n")
        elif kind == "table":
            header, rows = payload
            lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
            lines += ["| " + " | ".join(r) + " |" for r in rows]
            out.append("\n".join(lines) + "\n")
        elif kind == "img":
            path, caption = payload
            out.append(f"![{Path(path).stem}]({path})\n\n*{caption}*\n")
        elif kind == "video":
            path, poster, caption = payload
            shown = f"![{caption}]({poster})" if poster else caption
            out.append(f"[{shown}]({path}) *{caption}: video {Path(path).name}*\n")
    return "\n".join(out)


def to_html(blocks: list[Block], title: str = "kdtransfer report") -> str:
    e = html.escape
    body: list[str] = []
    for kind, payload in blocks:
        if kind in ("h1", "h2", "p"):
            body.append(f"<{kind}>{e(payload)}</{kind}>")
        elif kind == "ul":
            body.append("<ul>" + "".join(f"<li>{e(i)}</li>" for i in payload) + "</ul>")
        elif kind == "table":
            header, rows = payload
            head = "".join(f"<th>{e(h)}</th>" for h in header)
            cells = "".join("<tr>" + "".join(f"<td>{e(c)}</td>" for c in r) + "</tr>" for r in rows)
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{cells}</tbody></table>")
        elif kind == "img":
            path, caption = payload
            body.append(
                f'<figure><img src="{e(path)}" alt="{e(caption)}">'
                f"<figcaption>{e(caption)}</figcaption></figure>"
            )
        elif kind == "video":
            path, poster, caption = payload
            if Path(path).suffix == ".gif":
                media = f'<img src="{e(path)}" alt="{e(caption)}">'
            else:
                extra = f' poster="{e(poster)}"' if poster else ""
                media = f'<video controls muted loop src="{e(path)}"{extra}></video>'
            body.append(f"<figure>{media}<figcaption>{e(caption)}</figcaption></figure>")
    style = (
        "body{font-family:sans-serif;max-width:70em;margin:2em auto;line-height:1.4}"
        "table{border-collapse:collapse;font-size:0.8em}td,th{border:1px solid #ccc;"
        "padding:2px 6px}img{max-width:100%}figcaption{font-style:italic;font-size:0.9em}"
    )
    return (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{e(title)}</title>"
        f"<style>{style}</style></head><body>" + "\n".join(body) + "</body></html>\n"
    )


def write_report(run: RunLog, out: Path, figures: dict[str, Path], html_too: bool = True):
    """Write ``report.md`` (and ``report.html``) into ``out``; returns their paths."""
    out = Path(out)
    rel = {k: Path(p).resolve().relative_to(out.resolve()).as_posix() for k, p in figures.items()}
    blocks = build_blocks(run, rel)
    paths = {"markdown": out / "report.md"}
    with atomic_file(paths["markdown"], True) as tmp:
        tmp.write_text(to_markdown(blocks), encoding="utf-8")
    if html_too:
        paths["html"] = out / "report.html"
        with atomic_file(paths["html"], True) as tmp:
            tmp.write_text(to_html(blocks), encoding="utf-8")
    return paths
