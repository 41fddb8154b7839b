"""The report.md and pictures of `tgt study analyze` on pairwise battles (evaluation/study/battles.py)."""

from __future__ import annotations

import numpy as np

from tgt_dataset.input_guard import md_escape as e

from .report import _p, _plt


def _f(x, fmt="{:.0f}") -> str:
    return "–" if x is None else fmt.format(x)


def elo_plot(path, res: dict) -> None:
    """Elo with its 95 % interval per system, best on top."""
    plt = _plt()
    order = [s for s in res["ranking"] if s in res["elo"]] if res["design"] == "elo" else \
        sorted(res["elo"], key=lambda s: -(res["elo"][s]["elo"] or 0))
    order = order[::-1]
    fig, ax = plt.subplots(figsize=(7, 0.45 * len(order) + 1.2))
    for n, s in enumerate(order):
        v = res["elo"][s]
        if v["elo"] is None:
            continue
        lo, hi = (v["ci95"][0] or v["elo"], v["ci95"][1] or v["elo"])
        ax.errorbar([v["elo"]], [n], xerr=[[v["elo"] - lo], [hi - v["elo"]]], fmt="o", capsize=4, color="#3366cc")
        ax.text(hi + 4, n, f"{v['elo']:.0f} [{lo:.0f}, {hi:.0f}]", va="center", fontsize=8, color="#444")
    ax.set_yticks(range(len(order)), order)
    ax.axvline(1000, color="#999", lw=0.8, ls="--")
    ax.set(xlabel="Elo (Bradley-Terry; 95% interval from a bootstrap over raters)", title="Elo ratings")
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def win_fraction_plot(path, res: dict) -> None:
    plt = _plt()
    names = res["systems_order"]
    m = np.array([[np.nan if x is None else x for x in row] for row in res["win_fraction"]], float)
    fig, ax = plt.subplots(figsize=(0.7 * len(names) + 3, 0.7 * len(names) + 2))
    ax.imshow(m, cmap="RdBu", vmin=0, vmax=1)
    for i in range(len(names)):
        for j in range(len(names)):
            if np.isfinite(m[i, j]):
                ax.text(j, i, f"{m[i, j]:.2f}", ha="center", va="center", fontsize=7)
    ax.set_xticks(range(len(names)), names, rotation=40, ha="right", fontsize=8)
    ax.set_yticks(range(len(names)), names, fontsize=8)
    ax.set(title="share of the decided votes the row won against the column", xlabel="against", ylabel="system")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def battles_report_md(res: dict, source: str, pictures: list[str]) -> str:
    lines = [f"# Pairwise battles: {res['votes']} votes of {res['raters']} raters on {res['inputs']} inputs", "",
             f"Votes from `{e(source)}`. Outcomes: " + ", ".join(f"{e(k)} {v}" for k, v in res["outcomes"].items())
             + ".", ""]
    lines += elo_section_md(res).splitlines()
    names = res["systems_order"]
    lines += ["", "## Win fractions (row against column, decided votes only)", "",
              "| | " + " | ".join(e(s) for s in names) + " |", "|---" * (len(names) + 1) + "|"]
    for i, s in enumerate(names):
        lines.append(f"| {e(s)} | " + " | ".join(_f(x, "{:.2f}") for x in res["win_fraction"][i]) + " |")
    lines += _mismatch_md(res) + _reasons_md(res)
    lines += [""] + [f"![{p}]({p})" for p in pictures] + ["", "ranking: " + " > ".join(res["ranking"]), ""]
    return "\n".join(lines)


def elo_section_md(res: dict) -> str:
    """The Elo table (with its rule and bootstrap) as a Markdown section."""
    lines = []
    b = res["bootstrap"]
    rule = ("the published script's pairs (a system enters the fit only when it won strongly and weakly in both "
            "seats and, when the votes have ties, tied in both)" if res["rule"] == "published" else "every vote")
    lines += ["## Elo (Bradley-Terry, as the GENEA leaderboard fits it)", "",
              "Weights: a strong win 4, a weak win 2, a tie 1 each way; scale 400 around 1000; fitted on " + rule
              + f". 95 % intervals: 2.5 / 97.5 % quantiles of {b['rounds']} bootstrap rounds over raters (seed "
              f"{b['seed']}).", "", "| system | Elo | 95 % interval | votes |", "|---|---|---|---|"]
    order = sorted(res["elo"], key=lambda s: (-(res["elo"][s]["elo"] if res["elo"][s]["elo"] is not None else -1e9),
                                              s))
    for s in order:
        v = res["elo"][s]
        note = "" if v["fitted"] else " (not fitted by the published rule: kept at 1000)"
        lines.append(f"| {e(s)}{note} | {_f(v['elo'])} | [{_f(v['ci95'][0])}, {_f(v['ci95'][1])}] | {v['votes']} |")
    out = {s: v["rounds_left_out"] for s, v in res["elo"].items() if v.get("rounds_left_out")}
    if out:
        lines += ["", "Bootstrap rounds whose fit left a system out (the published rule; it keeps 1000 there): "
                  + ", ".join(f"{e(s)} {n}" for s, n in sorted(out.items())) + ". `elo_rule=all_votes` fits every "
                  "vote."]
    if b["not_converged"]:
        lines += ["", f"{b['not_converged']} bootstrap rounds did not converge (a system won every vote it had)."]
    return "\n".join(lines) + "\n"


def _mismatch_md(res: dict) -> list[str]:
    lines = []
    if res["mismatch"]:
        lines += ["", "## Matched against mismatched speech", "",
                  "Each system against itself driven by another utterance: the share of the decisive votes won by "
                  "the matched version (two-sided binomial test against 1/2, Holm over the systems), and the "
                  "leaderboard's split-ties win rate (strong wins count twice, ties half) with its rater bootstrap.",
                  "", "| system | votes | matched wins | mismatched wins | ties | matched share | p | p (Holm) | "
                  "win rate (95 % interval) |", "|---|---|---|---|---|---|---|---|---|"]
        for r in res["mismatch"]:
            wr = r.get("matched_win_rate")
            ci = r.get("matched_win_rate_ci95", [None, None])
            lines.append(f"| {e(r['system'])} | {r['votes']} | {r['matched_wins']} | {r['mismatched_wins']} | "
                         f"{r['ties']} | {_f(r['matched_share'], '{:.0%}')} | {_p(r['p'])} | {_p(r['p_holm'])} | "
                         + (f"{wr:.2f} [{_f(ci[0], '{:.2f}')}, {_f(ci[1], '{:.2f}')}]" if wr is not None else "–")
                         + " |")
    return lines


def _reasons_md(res: dict) -> list[str]:
    rc = res["reasons"]
    lines = ["", "## Reasons given (JUICE)", ""]
    if rc["overall"]:
        lines += ["| reason | times given |", "|---|---|"] + [f"| {e(k)} | {v} |" for k, v in rc["overall"].items()]
    lines += ["", f"{rc['votes_without_reason']} votes gave no reason; {rc['other_reason_given']} wrote one of "
              "their own."]
    return lines
