defaults:
  - common
  - _self_
study: ${ws:study}                       # the `tgt study export` folder (its private/key.json)
results: ${study}/results.csv            # the MTurk batch results CSV
out: ${study}/imported                   # artifact: ratings.parquet, checks.parquet, workers.parquet, report.md
filters:                                 # the worker filters of `tgt annotate import` (annotation/workers.py)
  min_approved: 100                      # keep workers with MORE than this many approved tasks (paper: > 100)
  min_approval_rate: 0.9                 # keep workers with a lifetime approval rate OVER this (paper: > 90%)
  attention_min_agreement: 1.0           # share of an assignment's attention checks it must pass (1.0: all)
  attention_rule: all                    # all: every assignment passes | mean: mean share over a worker's assignments
  attention_missing: pass                # verdict for a worker who answered no attention check: pass | fail
  min_work_time_s: 30.0                  # an assignment faster than this is implausible
  min_work_time_ratio: 1.0               # ... or faster than this many times the session's speech (each page once)
  drop_rejected: true                    # filter assignments the requester rejected
