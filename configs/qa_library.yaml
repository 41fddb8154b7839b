defaults:
  - common
  - _self_
library: ${ws:libraries}     # a `tgt build-libraries` output folder
out: ${ws:qa}/library.rrd    # the rerun recording written (open with `rerun <out>`)
which: all                   # all | imagistic | beat | no_gesture (or a comma list)
clusters: 12                 # imagistic: the largest clusters shown, side by side
per_cluster: 3               # imagistic: members shown per cluster (the medoid first)
beats: 12                    # beats shown, spread over keyframe counts
no_gestures: 12              # no-gesture motions shown
screenshot: null             # a .png path: also render the recording with the headless rerun viewer
window_size: 1600x1000       # screenshot size in logical points
bind: 127.0.0.1              # address the screenshot's viewer listens on while it renders (this machine only)
