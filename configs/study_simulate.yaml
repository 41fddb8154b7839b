defaults:
  - common
  - _self_
study: ${ws:study}                       # a `tgt study export` folder (its private/key.json and input.csv)
truth: ???                               # true mean rating per system (0-100), e.g. "truth={ground_truth: 70, ours: 55}"
raters: 40                               # simulated workers; rater r answers session r mod sessions
bias_sd: 8.0                             # a rater's own offset
noise_sd: 12.0                           # one rating's noise
stimulus_sd: 0.0                         # per-stimulus deviation from its system's mean (shared by raters)
inattentive: 0.1                         # fraction answering at random, fast, missing the checks
low_approval: 0.05                       # fraction whose approval rate fails the worker filter
mismatch_penalty: 30.0                   # the mismatched-speech stimulus is this much worse than its reference
tie_band: 5.0                            # pairwise: "no preference" when the two perceived ratings are this close
strong_band: 20.0                        # pairwise five-level: "clearly better" when they differ at least this much
velocity_slope: 0.0                      # rating points per rad/s of a stimulus's arm angular velocity above the mean
out: ${study}/results.csv                # an MTurk batch results CSV (+ <out>.truth.json: who was inattentive)
