"""The pictures and the report.md of `tgt study analyze`."""

from __future__ import annotations

import numpy as np
import pandas as pd

from tgt_dataset.input_guard import md_escape as e


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def boxplot(path, ratings: pd.DataFrame, order: list[str], question: str) -> None:
    plt = _plt()
    use = ratings[(ratings["kind"] == "system") & (ratings["page_kind"] == "rating")]
    data = [use.loc[use["system"] == s, "rating"].to_numpy(float) for s in order]
    fig, ax = plt.subplots(figsize=(1.4 * len(order) + 2, 4))
    ax.boxplot(data, tick_labels=order, showmeans=True, meanprops={"marker": "^", "markersize": 5})
    ax.set(ylabel="rating (0-100)", ylim=(-2, 102), title=question)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def significance_plot(path, beats: np.ndarray, order_names: list[str], systems: list[str], title: str) -> None:
    """Rows beat columns: green (row significantly better), red (worse), grey (no significant difference)."""
    plt = _plt()
    from matplotlib.colors import ListedColormap

    idx = [systems.index(s) for s in order_names]
    m = np.asarray(beats)[np.ix_(idx, idx)].astype(float)
    np.fill_diagonal(m, np.nan)
    fig, ax = plt.subplots(figsize=(1.0 * len(idx) + 2.5, 1.0 * len(idx) + 1.5))
    ax.imshow(m, cmap=ListedColormap(["#d9534f", "#d0d0d0", "#5cb85c"]), vmin=-1.5, vmax=1.5)
    for i in range(len(idx)):
        for j in range(len(idx)):
            if i != j:
                ax.text(j, i, {1: "better", -1: "worse", 0: "n.s."}[int(m[i, j])], ha="center", va="center",
                        fontsize=8)
    ax.set_xticks(range(len(idx)), order_names, rotation=30, ha="right")
    ax.set_yticks(range(len(idx)), order_names)
    ax.set(title=title, xlabel="compared with", ylabel="system")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def velocity_plot(path, df: pd.DataFrame, order: list[str], stats: dict, ylabel: str) -> None:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    for s in order:
        d = df[df["system"] == s]
        ax.scatter(d["arm_angular_velocity"], d["score"], label=s, s=22, alpha=0.8)
    t = "mean arm angular velocity vs rating"
    if "pearson_r" in stats:
        t += f"\nPearson r = {stats['pearson_r']:.2f}, Spearman ρ = {stats['spearman_rho']:.2f}"
    ax.set(xlabel="mean arm angular velocity of the stimulus (rad/s)", ylabel=ylabel, title=t)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _p(p: float) -> str:
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def report_md(key: dict, res: dict, vel: dict, imported: dict, alpha: float, n_boot: int, pictures: list[str]) -> str:
    design, systems = key["design"], key["systems"]
    lines = [f"# Rating study: {e(key['question'])} ({design})", "",
             f"Question asked: *{e(key['question_text'])}*", "",
             f"{len(key['items'])} speech items, {len(systems)} systems. Imported: {imported.get('kept_assignments', '?')}"
             f" of {imported.get('assignments', '?')} assignments kept ({imported.get('filtered_workers', '?')} of "
             f"{imported.get('workers', '?')} workers excluded; every exclusion and its reason is in the import's "
             "report.md).", ""]
    if design == "parallel":
        lines += [f"## Ratings (median, {100 * (1 - alpha):.0f}% bootstrap CI over ratings, {n_boot} resamples)", "",
                  "| system | n | median | CI | mean | sd |", "|---|---|---|---|---|---|"]
        for s in res["ranking"]:
            r = res["systems"][s]
            lines.append(f"| {e(s)} | {r['n']} | {r['median']:.1f} | [{r['ci_low']:.1f}, {r['ci_high']:.1f}] | "
                         f"{r['mean']:.1f} | {r['sd']:.1f} |")
        lines += ["", f"## Pairwise Wilcoxon signed-rank tests (two-sided, paired by rater and page; "
                  f"Holm-Bonferroni over {len(res['tests'])} comparisons, α = {alpha})", "",
                  f"{res['paired_observations']} paired observations (rater × page).", "",
                  "| A | B | median A−B | mean A−B | p | p (Holm) | significant |", "|---|---|---|---|---|---|---|"]
        for t in res["tests"]:
            lines.append(f"| {e(t['a'])} | {e(t['b'])} | {t['median_difference']:.1f} | {t['mean_difference']:.1f} | "
                         f"{_p(t['p'])} | {_p(t['p_holm'])} | {'yes: ' + e(t['winner']) + ' better' if t['significant'] else 'no'} |")
        lines += anova_tukey_md(res["anova_tukey"], alpha)
        lines += ["", "The ranking and the table of which system beats which below use the "
                  + ("pairwise Wilcoxon tests with Holm's correction." if res.get("test", "wilcoxon_holm") ==
                     "wilcoxon_holm" else "repeated-measures ANOVA and Tukey HSD (the paper's test).")]
    else:
        lines += [f"## Preferences (two-sided binomial tests of the decided answers; Holm-Bonferroni, α = {alpha})", "",
                  "| A | B | prefer A | prefer B | no preference | p | p (Holm) | significant |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in res["pairs"]:
            lines.append(f"| {e(r['a'])} | {e(r['b'])} | {r['prefer_a']} ({r['share_a']:.0%}) | {r['prefer_b']} "
                         f"({r['share_b']:.0%}) | {r['no_preference']} ({r['share_none']:.0%}) | {_p(r['p'])} | "
                         f"{_p(r['p_holm'])} | {'yes: ' + e(r['winner']) if r['significant'] else 'no'} |")
        lines += ["", "Win share (times preferred / times shown): " +
                  ", ".join(f"{e(s)} {res['win_share'][s]:.0%}" for s in res["ranking"])]
    order = res["ranking"]
    b = np.asarray(res["beats"])
    lines += ["", "## Which system beats which (row vs column: + significantly better, − worse, = no significant "
              "difference)", "", "| | " + " | ".join(e(s) for s in order) + " |", "|---" * (len(order) + 1) + "|"]
    for s in order:
        i = systems.index(s)
        cells = ["" if s == o else {1: "+", -1: "−", 0: "="}[int(b[i, systems.index(o)])] for o in order]
        lines.append(f"| {e(s)} | " + " | ".join(cells) + " |")
    lines += ["", "## Arm angular velocity and rating", ""]
    if "pearson_r" in vel:
        lines.append(f"Over {vel['n']} stimuli: Pearson r = {vel['pearson_r']:.3f} (p {_p(vel['pearson_p'])}), "
                     f"Spearman ρ = {vel['spearman_rho']:.3f} (p {_p(vel['spearman_p'])}).")
    else:
        lines.append(f"Too few distinct stimuli ({vel['n']}) for a correlation.")
    lines += [""] + [f"![{p}]({p})" for p in pictures] + ["", "ranking: " + " > ".join(order), ""]
    return "\n".join(lines)


def anova_tukey_md(at: dict, alpha: float) -> list[str]:
    """The paper's test: one-way repeated-measures ANOVA (raters as subjects) and Tukey HSD."""
    a = at["anova"]
    lines = ["", f"## One-way repeated-measures ANOVA and Tukey HSD (the paper's test; raters as subjects, "
             f"α = {alpha})", ""]
    if not np.isfinite(a["F"]):
        return lines + [f"Too few raters who rated every system ({a['n']}) for the ANOVA.", ""]
    lines += [f"{a['n']} raters rated all {a['k']} systems. F({a['df_systems']}, {a['df_error']}) = {a['F']:.2f}, "
              f"p {_p(a['p'])}; Greenhouse-Geisser ε = {a['epsilon_gg']:.3f}, corrected p {_p(a['p_gg'])}; "
              f"partial η² = {a['partial_eta_sq']:.3f}.", "",
              f"| A | B | mean A−B | {100 * (1 - alpha):.0f}% CI (Tukey) | q | p (Tukey) | significant |",
              "|---|---|---|---|---|---|---|"]
    for t in at["tukey"]:
        lines.append(f"| {e(t['a'])} | {e(t['b'])} | {t['mean_difference']:.1f} | [{t['ci_low']:.1f}, "
                     f"{t['ci_high']:.1f}] | {t['q']:.2f} | {_p(t['p'])} | "
                     f"{'yes: ' + e(t['winner']) + ' better' if t['significant'] else 'no'} |")
    return lines
