defaults:
  - common
  - _self_
corpus: ${ws:annotated}           # a corpus with gestures (the annotated corpus shows the consensus)
segment: ""                       # segment id to show ("" = the first segment with gestures)
annotations: ${ws:annotations}    # the import artifact, for each worker's spans ("" = do not show workers)
out: ${ws:qa}/annotations.rrd     # the rerun recording to write
video_dir: null                   # folder with <video>.mp4 to show the frame under the 2D skeleton (null = skeleton only)
stream_2d: 2d                     # 2D pose stream drawn in image space
stream_3d: 3d                     # 3D pose stream drawn in 3D
spawn: false                      # open the rerun viewer on the recording (once it is written whole)
bind: 127.0.0.1                   # address the viewer (and a screenshot's viewer) listens on: this machine only; 0.0.0.0 lets other machines connect
port: 0                           # the viewer's port (0 = a free one; a busy port is refused)
screenshot: null                  # write a PNG of the timeline view here (rerun's --screenshot-to when a display exists, else matplotlib)
