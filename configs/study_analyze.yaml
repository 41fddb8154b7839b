defaults:
  - common
  - _self_
study: ${ws:study}                       # the `tgt study export` folder
imported: ${study}/imported              # the `tgt study import` artifact
alpha: 0.05                              # family-wise error rate (Holm-Bonferroni over all pairs of systems)
bootstrap: 2000                          # resamples of the median's confidence interval
include_filtered: false                  # true: analyse every assignment, excluded ones too
preset: default                          # default | paper: fills test when null (wilcoxon_holm / anova_tukey)
test: null                               # null: the preset's; parallel: which test ranks the systems (both are reported):
                                         #   wilcoxon_holm (pairwise Wilcoxon signed-rank, Holm) | anova_tukey
                                         #   (one-way repeated-measures ANOVA + Tukey HSD: the paper's)
elo_rounds: 10000                        # battles / pairwise: bootstrap rounds over raters for the Elo intervals
elo_seed: 42                             # the bootstrap's seed (42: the GENEA leaderboard's, its rounds reproduced)
elo_rule: null                           # published (the leaderboard script's pairs) | all_votes (every vote fitted)
                                         #   (null: published for a battle CSV, all_votes for a study exported here)
out: ${study}/analysis                   # artifact: results.json, report.md, boxplot.png, significance.png, velocity.png
                                         #   (battles: elo.json, elo.png, win_fraction.png)
