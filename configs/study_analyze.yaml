defaults:
  - common
  - _self_
study: ${ws:study}                       # the `tgt study export` folder
imported: ${study}/imported              # the `tgt study import` artifact
alpha: 0.05                              # family-wise error rate (Holm-Bonferroni over all pairs of systems)
bootstrap: 2000                          # resamples of the median's confidence interval
include_filtered: false                  # true: analyse every assignment, excluded ones too
out: ${study}/analysis                   # artifact: results.json, report.md, boxplot.png, significance.png, velocity.png
